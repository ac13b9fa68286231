// The map view: occupancy map, bins, parts, robot footprint (estimate and truth), global path,
// elastic band, laser points and dynamic obstacles, drawn on a canvas in the map frame W.
import {getImage, getJson} from './api.js';

// Part footprints (catalogue sizes, m) and colours; the map shows parts from above.
const PART_SIZE = {cover_plate_a: [0.50, 0.35], cover_plate_b: [0.35, 0.25],
                   battery_module: [0.303, 0.223], l_bracket: [0.15, 0.06]};
const CLASS_COLOR = {cover_plate_a: '#aab3bf', cover_plate_b: '#74b0dd',
                     battery_module: '#2f9e44', l_bracket: '#d9480f'};

export class MapView {
  constructor() {
    this.canvas = document.getElementById('map-canvas');
    this.ctx = this.canvas.getContext('2d');
    this.runId = null;
    this.info = null;   // {footprint_m, map, bins}
    this.image = null;  // occupancy map bitmap
    this.state = null;
    // Default view: the scenario's default walls (x in [-5, 5], y in [-4, 4]).
    this.view = {xmin: -5.2, xmax: 5.2, ymin: -4.2, ymax: 4.2};
  }

  async setRun(runId) {
    this.runId = runId;
    this.info = null;
    this.image = null;
    this.state = null;
    if (!runId) return this.render();
    try {
      this.info = await getJson(`/api/runs/${runId}/map`);
      if (this.info.map) {
        const m = this.info.map;
        this.view = {xmin: m.origin.x, ymin: m.origin.y,
                     xmax: m.origin.x + m.width * m.resolution_m, ymax: m.origin.y + m.height * m.resolution_m};
        this.image = (await getImage(`/api/runs/${runId}/map.png`)).bitmap;
      }
    } catch { /* a run without map data: the default view */ }
    this.render();
  }

  update(state) {
    this.state = state;
    this.render();
  }

  // World (x, y) to canvas pixels, y up, equal scale on both axes.
  transform() {
    const {xmin, xmax, ymin, ymax} = this.view;
    const scale = Math.min(this.canvas.width / (xmax - xmin), this.canvas.height / (ymax - ymin));
    const ox = (this.canvas.width - scale * (xmax - xmin)) / 2;
    const oy = (this.canvas.height - scale * (ymax - ymin)) / 2;
    return {scale, px: (x) => ox + (x - xmin) * scale, py: (y) => this.canvas.height - oy - (y - ymin) * scale};
  }

  rect(t, x, y, yaw, length, width, fill, stroke, dash = [], heading = false) {
    const ctx = this.ctx;
    ctx.save();
    ctx.translate(t.px(x), t.py(y));
    ctx.rotate(-yaw);
    ctx.setLineDash(dash);
    if (fill) { ctx.fillStyle = fill; ctx.fillRect(-length * t.scale / 2, -width * t.scale / 2, length * t.scale, width * t.scale); }
    if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = 2; ctx.strokeRect(-length * t.scale / 2, -width * t.scale / 2, length * t.scale, width * t.scale); }
    // Heading tick along +x.
    if (stroke && heading) { ctx.beginPath(); ctx.moveTo(0, 0); ctx.lineTo(length * t.scale / 2, 0); ctx.stroke(); }
    ctx.restore();
  }

  render() {
    const ctx = this.ctx;
    const t = this.transform();
    ctx.setLineDash([]);
    ctx.fillStyle = '#fafafa';
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    if (this.image && this.info && this.info.map) {
      const v = this.view;
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(this.image, t.px(v.xmin), t.py(v.ymax), (v.xmax - v.xmin) * t.scale, (v.ymax - v.ymin) * t.scale);
    } else {
      ctx.strokeStyle = '#e3e5e8';
      for (let x = Math.ceil(this.view.xmin); x <= this.view.xmax; ++x) { ctx.beginPath(); ctx.moveTo(t.px(x), t.py(this.view.ymin)); ctx.lineTo(t.px(x), t.py(this.view.ymax)); ctx.stroke(); }
      for (let y = Math.ceil(this.view.ymin); y <= this.view.ymax; ++y) { ctx.beginPath(); ctx.moveTo(t.px(this.view.xmin), t.py(y)); ctx.lineTo(t.px(this.view.xmax), t.py(y)); ctx.stroke(); }
    }
    if (this.info && this.info.tray) {
      const tray = this.info.tray;
      this.rect(t, tray.center[0], tray.center[1], 0, tray.size_m[0], tray.size_m[1], 'rgba(120, 120, 120, 0.15)', '#777');
    }
    for (const body of (this.info && this.info.static_bodies) || []) {
      this.rect(t, body.pose.x, body.pose.y, body.pose.yaw, body.size_x_m, body.size_y_m, 'rgba(60, 60, 60, 0.35)', null);
    }
    for (const bin of (this.info && this.info.bins) || []) {
      this.rect(t, bin.pose.x, bin.pose.y, bin.pose.yaw, bin.size_x_m, bin.size_y_m, '#ffffff', CLASS_COLOR[bin.class] || '#555');
      ctx.fillStyle = '#333'; ctx.font = '11px sans-serif';
      ctx.fillText(bin.class || bin.id, t.px(bin.pose.x) - 30, t.py(bin.pose.y) + 4);
    }
    const s = this.state;
    if (!s) return;
    for (const part of s.parts || []) {
      const size = PART_SIZE[part.class] || [0.2, 0.2];
      this.rect(t, part.p[0], part.p[1], part.yaw || 0, size[0], size[1], CLASS_COLOR[part.class] || '#888', part.where === 'held' ? '#000' : null);
    }
    for (const o of s.obstacles || []) {
      ctx.fillStyle = 'rgba(156, 54, 181, 0.55)';
      if (o.shape === 'cylinder') {
        ctx.beginPath(); ctx.arc(t.px(o.pose.x), t.py(o.pose.y), o.size_x_m / 2 * t.scale, 0, 2 * Math.PI); ctx.fill();
      } else {
        this.rect(t, o.pose.x, o.pose.y, o.pose.yaw, o.size_x_m, o.size_y_m, 'rgba(156, 54, 181, 0.55)', null);
      }
    }
    if ((s.global_path || []).length > 1) {
      ctx.strokeStyle = '#1a9b4b'; ctx.lineWidth = 2; ctx.beginPath();
      s.global_path.forEach((p, i) => (i ? ctx.lineTo(t.px(p[0]), t.py(p[1])) : ctx.moveTo(t.px(p[0]), t.py(p[1]))));
      ctx.stroke();
    }
    ctx.strokeStyle = 'rgba(240, 140, 0, 0.8)'; ctx.lineWidth = 1;
    for (const b of s.elastic_band || []) { ctx.beginPath(); ctx.arc(t.px(b.x), t.py(b.y), Math.max(1, b.r * t.scale), 0, 2 * Math.PI); ctx.stroke(); }
    ctx.fillStyle = '#e03131';
    for (const p of s.laser_points || []) ctx.fillRect(t.px(p[0]) - 1, t.py(p[1]) - 1, 2, 2);
    const footprint = (this.info && this.info.footprint_m) || [1.08, 0.63];
    this.rect(t, s.base_truth.x, s.base_truth.y, s.base_truth.yaw, footprint[0], footprint[1], null, '#111', [], true);
    this.rect(t, s.base_estimate.x, s.base_estimate.y, s.base_estimate.yaw, footprint[0], footprint[1], null, '#2a6fdb', [6, 4], true);
  }
}
