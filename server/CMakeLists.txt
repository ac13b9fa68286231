# The mission layer (the composition root), the results store, the REST/SSE API and the evbsort
# command line. Dependencies point one way: cli -> api, store -> mission -> skills, planning,
# perception, sim (scripts/check-deps checks the includes).
add_subdirectory(mission)
add_subdirectory(store)
add_subdirectory(api)
add_subdirectory(cli)
