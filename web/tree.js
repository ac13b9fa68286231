// The tree view: every node with its live status in colour, the current (deepest running) node
// highlighted, and each node's running time and failures (its own / its subtree's).
const $ = (id) => document.getElementById(id);

function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({'&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;'}[c]));
}

export function renderTree(tree) {
  const view = $('tree-view');
  if (!tree || !tree.nodes || !tree.nodes.length) {
    view.textContent = 'no tree yet';
    return;
  }
  $('tree-current').textContent = tree.current_node ? `current: ${tree.current_node}` : '';
  const children = new Map();
  for (const node of tree.nodes) {
    if (!children.has(node.parent)) children.set(node.parent, []);
    children.get(node.parent).push(node);
  }
  const known = new Set(tree.nodes.map((n) => n.uid));
  const roots = tree.nodes.filter((n) => !known.has(n.parent));
  const lines = [];
  const walk = (node, depth) => {
    const fig = `${node.time_s.toFixed(1)} s` +
      (node.subtree_failures ? `, failures ${node.failures}/${node.subtree_failures}` : '');
    lines.push(`<div class="node${node.current ? ' current' : ''}" data-uid="${node.uid}" data-status="${node.status}" ` +
      `style="padding-left:${depth * 14}px"><span class="st ${node.status}">${node.status}</span>` +
      `${escapeHtml(node.name)} <small>${escapeHtml(node.type)}</small><span class="fig">${fig}</span></div>`);
    for (const child of children.get(node.uid) || []) walk(child, depth + 1);
  };
  roots.forEach((root) => walk(root, 0));
  view.innerHTML = lines.join('');
}
