// Blackboards: the key/value store a tree's nodes share, one per subtree, with remapping.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <typeindex>
#include <unordered_map>
#include <vector>

#include "bt/any.h"

namespace evb::bt {

namespace detail {
struct StringHash {
  using is_transparent = void;
  std::size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
};
}  // namespace detail

/// A key/value store. A subtree's blackboard has a parent: keys remapped explicitly
/// (internal -> external) or, with auto-remapping, every key not starting with '_', live in the
/// parent. Keys starting with '@' always refer to the root blackboard. Entry addresses are
/// stable for the blackboard's lifetime, so nodes resolve their ports once at construction.
/// Not thread-safe: it belongs to the thread that ticks its tree.
class Blackboard {
 public:
  using Ptr = std::shared_ptr<Blackboard>;

  struct Entry {
    Any value;
    std::type_index declared_type = typeid(void);  // type of the first typed port using it
    Any (*parse)(std::string_view) = nullptr;      // that port's converter from text
    std::uint64_t sequence_id = 0;                 // incremented by every write
  };

  static Ptr create(Ptr parent = nullptr);

  /// The entry of `key` (following remapping), nullptr if it does not exist.
  Entry* getEntry(std::string_view key);
  const Entry* getEntry(std::string_view key) const;
  /// The entry of `key`, created (where remapping says) if it does not exist.
  Entry* createEntry(std::string_view key, std::type_index declared_type = typeid(void),
                     Any (*parse)(std::string_view) = nullptr);
  /// `value`, converted to the entry's declared type when it is a text and the entry is typed
  /// (what SetBlackboard and script assignments do, as in BehaviorTree.CPP); throws BtError.
  static Any convertForEntry(const Entry& entry, Any value);

  /// Writes a value (creating the entry).
  void set(std::string_view key, Any value);
  /// The value of `key` converted to T, nullopt if missing or empty; throws BtError if it does
  /// not convert.
  template <typename T>
  std::optional<T> get(std::string_view key) const {
    const Entry* entry = getEntry(key);
    if (entry == nullptr || entry->value.empty()) return std::nullopt;
    return entry->value.template cast<T>();
  }
  /// Clears the value of an entry (the entry stays, so cached pointers remain valid).
  void unset(std::string_view key);

  void addSubtreeRemapping(std::string_view internal, std::string_view external);
  void enableAutoRemapping(bool enable) { autoremap_ = enable; }
  Blackboard* parent() const { return parent_.get(); }
  Blackboard& root();

  /// Keys stored in this blackboard itself (sorted), including entries remapped to a parent.
  std::vector<std::string> keys() const;
  /// Keys whose entries were created here (not remapped), sorted.
  std::vector<std::string> localKeys() const;

 private:
  explicit Blackboard(Ptr parent) : parent_(std::move(parent)) {}
  std::shared_ptr<Entry> findShared(std::string_view key) const;
  std::shared_ptr<Entry> createShared(std::string_view key, std::type_index type,
                                      Any (*parse)(std::string_view));

  struct Slot {
    std::shared_ptr<Entry> entry;
    bool local = false;
  };
  std::unordered_map<std::string, Slot, detail::StringHash, std::equal_to<>> storage_;
  std::unordered_map<std::string, std::string, detail::StringHash, std::equal_to<>> remapping_;
  Ptr parent_;
  bool autoremap_ = false;
};

}  // namespace evb::bt
