// The tree view as Groot2 draws a tree: boxes top-down, the root on top, edges from each parent to
// its children, live status colours with each node's running time and failures. Subtrees (and any
// node with children) fold and unfold; a click on a node shows its ports and the blackboard it
// reads, and sets or clears a breakpoint there. The bar above sets breakpoints by name, steps a
// paused run, and edits and reloads the tree.
import {deleteJson, getJson, getText, postJson} from './api.js';

const $ = (id) => document.getElementById(id);
const SVG = 'http://www.w3.org/2000/svg';
const BOX_W = 150, BOX_H = 46, GAP_X = 14, LEVEL_H = 78, MARGIN = 12;

function svg(tag, attributes = {}, parent = null) {
  const element = document.createElementNS(SVG, tag);
  for (const [key, value] of Object.entries(attributes)) element.setAttribute(key, value);
  if (parent) parent.appendChild(element);
  return element;
}

function clip(text, max) {
  return text.length > max ? `${text.slice(0, max - 1)}…` : text;
}

function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({'&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;'}[c]));
}

export class TreeView {
  constructor({onRunChanged = () => {}, banner = () => {}} = {}) {
    this.runId = null;
    this.tree = null;
    this.structure = '';     // the shape last laid out (uids, parents, folds)
    this.folded = new Map();  // path -> folded, as the person left it
    this.selected = null;     // uid whose details show
    this.onRunChanged = onRunChanged;
    this.banner = banner;
    this.boxes = new Map();   // uid -> <g>
    this.zoom = 1;
    $('tree-zoom-in').onclick = () => this.setZoom(this.zoom * 1.25);
    $('tree-zoom-out').onclick = () => this.setZoom(this.zoom / 1.25);
    $('tree-zoom-fit').onclick = () => this.fit();
    $('bp-form').onsubmit = (event) => { event.preventDefault(); this.addBreakpoint($('bp-node').value.trim()); };
    $('step-btn').onclick = () => this.act(async () => this.onRunChanged(await postJson(`/api/runs/${this.runId}/step`)));
    $('bp-clear').onclick = () => this.act(async () => { await deleteJson(`/api/runs/${this.runId}/breakpoints/all`); this.refreshBreakpoints(); });
    $('tree-edit-btn').onclick = () => this.toggleEditor();
    $('tree-reload-btn').onclick = () => this.reload();
  }

  setRun(runId) {
    this.runId = runId;
    this.tree = null;
    this.structure = '';
    this.selected = null;
    $('tree-view').innerHTML = runId ? '' : 'no run selected';
    $('node-details').hidden = true;
    $('tree-editor').hidden = true;
    $('tree-reload-result').textContent = '';
    $('bp-list').textContent = '';
  }

  async act(task) {
    try { await task(); } catch (error) { this.banner(`${error.message}${error.where ? ` (${error.where})` : ''}`); }
  }

  // ------------------------------------------------------------------ live statuses
  update(tree) {
    if (!tree || !tree.nodes || !tree.nodes.length) {
      $('tree-view').textContent = 'no tree yet';
      return;
    }
    this.tree = tree;
    $('tree-current').textContent = tree.current_node ? `current: ${tree.current_node}` : '';
    $('tree-version').textContent = `tree v${tree.version}` +
      (tree.version_pending ? `, v${tree.version_pending} takes over at the next part` : '');
    const hit = tree.breakpoint_hit;
    $('tree-paused').textContent = hit && tree.status === 'paused'
      ? `paused at ${hit.name} (${hit.type}, ${hit.step ? 'step' : 'breakpoint'}) at ${Number(hit.sim_time_s).toFixed(1)} s` : '';
    $('step-btn').disabled = tree.status !== 'paused';
    if (hit && tree.status === 'paused') this.unfoldTo(hit.uid);
    const shape = this.shapeOf(tree);
    if (shape !== this.structure) this.layout(tree, shape);
    for (const node of tree.nodes) {
      const box = this.boxes.get(node.uid);
      if (!box) continue;
      box.dataset.status = node.status;
      box.classList.toggle('current', node.current);
      box.classList.toggle('breakpoint', node.breakpoint);
      box.classList.toggle('hit', Boolean(hit && hit.uid === node.uid && tree.status === 'paused'));
      box.querySelector('.fig').textContent = `${node.time_s.toFixed(1)} s` +
        (node.subtree_failures ? ` · ${node.failures}/${node.subtree_failures} failed` : '');
    }
    if (this.selected !== null && !$('node-details').hidden) this.showDetails(this.selected, false);
  }

  // Where the run stopped must be in view: its folded ancestors open (once per stop).
  unfoldTo(uid) {
    const key = `${this.tree.version}:${uid}:${this.tree.breakpoint_hit.sim_time_s}`;
    if (key === this.unfoldedFor) return;
    this.unfoldedFor = key;
    const byUid = new Map(this.tree.nodes.map((n) => [n.uid, n]));
    for (let node = byUid.get(byUid.get(uid)?.parent); node; node = byUid.get(node.parent)) {
      this.folded.set(node.path, false);
    }
  }

  shapeOf(tree) {
    return `${tree.version}|` + tree.nodes.map((n) => `${n.uid}:${n.parent}:${this.isFolded(n) ? 1 : 0}`).join(',');
  }

  hasChildren(node) {
    return this.tree.nodes.some((n) => n.parent === node.uid);
  }

  // Subtrees start folded (the main tree shows its class subtrees side by side); others open.
  isFolded(node) {
    if (this.folded.has(node.path)) return this.folded.get(node.path);
    return node.type === 'SubTree';
  }

  // ------------------------------------------------------------------ drawing
  // A tidy top-down layout: leaves side by side, each parent centred over its children.
  layout(tree, shape) {
    this.structure = shape;
    const children = new Map();
    for (const node of tree.nodes) {
      if (!children.has(node.parent)) children.set(node.parent, []);
      children.get(node.parent).push(node);
    }
    const known = new Set(tree.nodes.map((n) => n.uid));
    const roots = tree.nodes.filter((n) => !known.has(n.parent));
    const visibleChildren = (node) => (this.isFolded(node) ? [] : children.get(node.uid) || []);
    const place = new Map();
    let nextX = 0, depthMax = 0;
    const walk = (node, depth) => {
      depthMax = Math.max(depthMax, depth);
      const kids = visibleChildren(node);
      if (!kids.length) {
        place.set(node.uid, {x: nextX, depth});
        nextX += BOX_W + GAP_X;
        return;
      }
      for (const kid of kids) walk(kid, depth + 1);
      const first = place.get(kids[0].uid), last = place.get(kids[kids.length - 1].uid);
      place.set(node.uid, {x: (first.x + last.x) / 2, depth});
    };
    roots.forEach((root) => walk(root, 0));
    const width = Math.max(nextX - GAP_X, BOX_W) + 2 * MARGIN;
    const height = (depthMax + 1) * LEVEL_H - (LEVEL_H - BOX_H) + 2 * MARGIN;

    const root = svg('svg', {width, height, viewBox: `0 0 ${width} ${height}`, class: 'tree-graph'});
    const edges = svg('g', {class: 'edges'}, root);
    this.boxes = new Map();
    for (const node of tree.nodes) {
      const at = place.get(node.uid);
      if (!at) continue;  // inside a folded subtree
      const x = MARGIN + at.x, y = MARGIN + at.depth * LEVEL_H;
      const parent = place.get(node.parent);
      if (parent) {
        const px = MARGIN + parent.x + BOX_W / 2, py = MARGIN + parent.depth * LEVEL_H + BOX_H;
        const cx = x + BOX_W / 2, mid = (py + y) / 2;
        svg('path', {d: `M${px},${py} C${px},${mid} ${cx},${mid} ${cx},${y}`}, edges);
      }
      const box = svg('g', {class: 'node', transform: `translate(${x},${y})`}, root);
      box.dataset.uid = node.uid;
      box.dataset.name = node.name;
      box.dataset.type = node.type;
      box.dataset.status = node.status;
      svg('rect', {width: BOX_W, height: BOX_H, rx: 6}, box);
      const title = svg('text', {x: 8, y: 16, class: 'name'}, box);
      title.textContent = clip(node.name || node.type, 20);
      const type = svg('text', {x: 8, y: 29, class: 'type'}, box);
      type.textContent = node.name && node.name !== node.type ? clip(node.type, 22) : '';
      svg('text', {x: 8, y: 41, class: 'fig'}, box);
      svg('circle', {cx: BOX_W - 10, cy: 10, r: 5, class: 'bp-dot'}, box);
      const tooltip = svg('title', {}, box);
      tooltip.textContent = `${node.path} (uid ${node.uid})`;
      if (this.hasChildren(node)) {
        const fold = svg('text', {x: BOX_W - 16, y: 41, class: 'fold'}, box);
        fold.textContent = this.isFolded(node) ? '▸' : '▾';
        fold.addEventListener('click', (event) => {
          event.stopPropagation();
          this.folded.set(node.path, !this.isFolded(node));
          this.update(this.tree);
        });
      }
      box.addEventListener('click', () => this.showDetails(node.uid, true));
      this.boxes.set(node.uid, box);
    }
    this.size = {width, height};
    const view = $('tree-view');
    view.innerHTML = '';
    view.appendChild(root);
    this.setZoom(this.zoom);
    this.scrollToHit();
  }

  setZoom(zoom) {
    this.zoom = Math.min(3, Math.max(0.15, zoom));
    const graph = $('tree-view').querySelector('svg');
    if (!graph || !this.size) return;
    graph.setAttribute('width', Math.round(this.size.width * this.zoom));
    graph.setAttribute('height', Math.round(this.size.height * this.zoom));
  }

  // The whole tree in the view's width.
  fit() {
    if (!this.size) return;
    this.setZoom(($('tree-view').clientWidth - 4) / this.size.width);
  }

  // The node a breakpoint stopped at, in the middle of the view.
  scrollToHit() {
    const hit = this.tree && this.tree.breakpoint_hit;
    const box = hit && this.tree.status === 'paused' ? this.boxes.get(hit.uid) : null;
    if (!box || this.scrolledFor === this.unfoldedFor) return;
    this.scrolledFor = this.unfoldedFor;
    box.scrollIntoView({block: 'center', inline: 'center'});
  }

  // ------------------------------------------------------------------ details, breakpoints
  async showDetails(uid, fromClick) {
    this.selected = uid;
    let details;
    try { details = await getJson(`/api/runs/${this.runId}/tree/nodes/${uid}`); } catch (error) {
      if (fromClick) this.banner(error.message);
      return;
    }
    if (this.selected !== uid) return;
    const panel = $('node-details');
    panel.hidden = false;
    const ports = details.ports.map((p) => `<tr><td>${escapeHtml(p.name)}</td><td>${p.direction}</td>` +
      `<td><code>${escapeHtml(p.written)}</code></td><td>${escapeHtml(p.value)}</td></tr>`).join('');
    const entries = Object.entries(details.blackboard).map(([k, v]) =>
      `<tr><td>${escapeHtml(k)}</td><td>${escapeHtml(v)}</td></tr>`).join('');
    panel.innerHTML =
      `<div class="details-head"><b>${escapeHtml(details.name)}</b> <small>${escapeHtml(details.type)} · uid ${details.uid} · ${details.status}</small>` +
      `<button id="details-bp">${details.breakpoint ? 'Clear breakpoint' : 'Set breakpoint'}</button>` +
      `<button id="details-close" title="Close">×</button></div>` +
      `<div class="path">${escapeHtml(details.path)}</div>` +
      `<table class="ports"><thead><tr><th>port</th><th></th><th>written</th><th>value</th></tr></thead><tbody>${ports ||
        '<tr><td colspan="4">no ports</td></tr>'}</tbody></table>` +
      `<table class="blackboard"><thead><tr><th>blackboard</th><th>value</th></tr></thead><tbody>${entries ||
        '<tr><td colspan="2">empty</td></tr>'}</tbody></table>`;
    $('details-close').onclick = () => { panel.hidden = true; this.selected = null; };
    $('details-bp').onclick = () => this.act(async () => {
      if (details.breakpoint) {
        await deleteJson(`/api/runs/${this.runId}/breakpoints/${details.uid}`);
      } else {
        await postJson(`/api/runs/${this.runId}/breakpoints`, {node: String(details.uid)});
      }
      await this.refreshBreakpoints();
      this.showDetails(uid, false);
    });
  }

  async addBreakpoint(node) {
    if (!node || !this.runId) return;
    await this.act(async () => {
      const answer = await postJson(`/api/runs/${this.runId}/breakpoints`, {node});
      this.showBreakpoints(answer.breakpoints);
      $('bp-node').value = '';
    });
  }

  async refreshBreakpoints() {
    if (!this.runId) return;
    const answer = await getJson(`/api/runs/${this.runId}/breakpoints`);
    this.showBreakpoints(answer.breakpoints);
  }

  showBreakpoints(list) {
    $('bp-list').textContent = list.length
      ? `breakpoints: ${list.map((b) => `${b.name} (${b.uid})`).join(', ')}` : '';
    $('bp-clear').disabled = !list.length;
  }

  // ------------------------------------------------------------------ reload
  async toggleEditor() {
    const editor = $('tree-editor');
    if (!editor.hidden) { editor.hidden = true; return; }
    await this.act(async () => {
      $('tree-xml').value = await getText(`/api/runs/${this.runId}/tree/xml`);
      editor.hidden = false;
    });
  }

  async reload() {
    const result = $('tree-reload-result');
    result.className = '';
    try {
      const answer = await postJson(`/api/runs/${this.runId}/tree`, {xml: $('tree-xml').value});
      result.textContent = `version ${answer.version} ${answer.status}: takes over ${answer.takes_over}`;
      result.className = 'ok';
    } catch (error) {
      const problems = (error.body && error.body.error && error.body.error.diagnostics) || [];
      result.textContent = problems.length
        ? problems.map((p) => `line ${p.line}: ${p.message}`).join('; ') : error.message;
      result.className = 'bad';
    }
  }
}
