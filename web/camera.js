// The camera view and the operator panel: the live image; when the tracker asks, which class and
// which point to click next, the clicks as markers, undo/clear/submit, then the overlay with
// Accept / Retry. In assist mode the robot's own proposal arrives already drawn: Accept it, or
// Retry to click the points yourself.
import {getImage, getJson, postJson, ApiError} from './api.js';

const $ = (id) => document.getElementById(id);

export class CameraView {
  constructor() {
    this.canvas = $('camera-canvas');
    this.ctx = this.canvas.getContext('2d');
    this.runId = null;
    this.live = null;        // latest live frame {bitmap, frame}
    this.request = null;     // pending operator request
    this.frozen = null;      // the frame shown while clicking
    this.clicks = [];
    this.outcome = null;     // {accepted, ..., overlay} after a submit
    this.busy = false;
    this.canvas.addEventListener('click', (e) => this.onClick(e));
    $('op-undo').onclick = () => { this.clicks.pop(); this.render(); };
    $('op-clear').onclick = () => { this.clicks = []; this.render(); };
    $('op-submit').onclick = () => this.submit();
    $('op-accept').onclick = () => this.accept();
    $('op-retry').onclick = () => { this.outcome = null; this.clicks = []; this.render(); };
    $('op-auto').onclick = () => this.auto();
  }

  setRun(runId) {
    this.runId = runId;
    this.live = null;
    this.resetRequest(null);
  }

  resetRequest(request) {
    this.request = request;
    this.frozen = null;
    this.clicks = [];
    this.outcome = null;
    $('op-rejection').hidden = true;
    this.render();
  }

  async pollCamera() {
    if (!this.runId) return;
    try {
      const image = await getImage(`/api/runs/${this.runId}/camera.png`);
      this.live = {bitmap: image.bitmap, frame: Number(image.headers.get('X-Frame-Number')),
                   time: Number(image.headers.get('X-Sim-Time-S'))};
      $('camera-info').textContent = `frame ${this.live.frame}, t = ${this.live.time.toFixed(1)} s`;
      // The clicks refer to the request's frame: freeze the first image of it (or later, while
      // the robot holds still waiting for the operator).
      if (this.request && !this.frozen && this.live.frame >= this.request.frame) this.frozen = this.live;
      this.render();
    } catch (error) {
      if (!(error instanceof ApiError) || error.code !== 'no_frame') $('camera-info').textContent = error.message;
    }
  }

  async pollOperator() {
    if (!this.runId) return;
    try {
      const answer = await getJson(`/api/runs/${this.runId}/operator`);
      if (!answer.pending) {
        if (this.request) this.resetRequest(null);
        return;
      }
      if (!this.request || this.request.request_id !== answer.request_id) {
        this.resetRequest(answer);
        $('op-picture').src = '';
        const picture = await getImage(answer.picture_url).catch(() => null);
        if (picture) $('op-picture').src = URL.createObjectURL(picture.blob);
        if (answer.last_rejection) this.showRejection(answer.last_rejection);
        if (answer.proposed && answer.last_outcome) await this.showProposal(answer.last_outcome);
      } else {
        this.request = answer;
      }
      this.render();
    } catch (error) { /* the run ended or is not live: nothing to answer */ }
  }

  // The robot's proposal, shown as a tracked outcome: Accept takes it, Retry lets you click.
  async showProposal(outcome) {
    const overlay = await getImage(outcome.overlay_url).catch(() => null);
    this.outcome = {...outcome, proposed: true, overlay: overlay ? overlay.bitmap : null};
  }

  onClick(event) {
    if (!this.request || this.outcome || !this.frozen) return;
    if (this.clicks.length >= this.request.labels.length) return;
    const rect = this.canvas.getBoundingClientRect();
    const u = (event.clientX - rect.left) * this.canvas.width / rect.width;
    const v = (event.clientY - rect.top) * this.canvas.height / rect.height;
    this.clicks.push({u: Math.round(u * 10) / 10, v: Math.round(v * 10) / 10});
    this.render();
  }

  showRejection(text) {
    $('op-rejection').textContent = `Rejected: ${text}`;
    $('op-rejection').hidden = false;
  }

  async submit() {
    if (!this.request || this.busy) return;
    this.busy = true;
    $('op-rejection').hidden = true;
    try {
      const outcome = await postJson(`/api/runs/${this.runId}/operator/points`,
                                     {frame: this.request.frame, points: this.clicks});
      this.outcome = outcome;
    } catch (error) {
      if (error instanceof ApiError && error.code === 'rejected' && error.body.error) {
        this.outcome = error.body.outcome || {accepted: false};
        this.outcome.accepted = false;
        this.showRejection(error.message);
      } else {
        this.showRejection(`${error.message} (${error.code} at ${error.where})`);
        if (error.code === 'stale_frame' || error.code === 'no_request') this.resetRequest(null);
      }
    }
    if (this.outcome && this.outcome.overlay_url) {
      const overlay = await getImage(this.outcome.overlay_url).catch(() => null);
      if (overlay) this.outcome.overlay = overlay.bitmap;
    }
    this.busy = false;
    this.render();
  }

  async accept() {
    try {
      await postJson(`/api/runs/${this.runId}/operator/accept`);
      this.resetRequest(null);
    } catch (error) { this.showRejection(error.message); }
  }

  async auto() {
    try {
      await postJson(`/api/runs/${this.runId}/operator/auto`);
      this.resetRequest(null);
    } catch (error) { this.showRejection(error.message); }
  }

  render() {
    const request = this.request;
    const shown = this.outcome && this.outcome.overlay ? {bitmap: this.outcome.overlay}
                : (request && this.frozen) ? this.frozen : this.live;
    const ctx = this.ctx;
    if (shown) {
      if (this.canvas.width !== shown.bitmap.width) this.canvas.width = shown.bitmap.width;
      if (this.canvas.height !== shown.bitmap.height) this.canvas.height = shown.bitmap.height;
      ctx.drawImage(shown.bitmap, 0, 0);
    } else {
      ctx.fillStyle = '#111';
      ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    }
    this.clicks.forEach((p, i) => {
      ctx.strokeStyle = '#ffd43b'; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(p.u, p.v, 7, 0, 2 * Math.PI); ctx.stroke();
      ctx.beginPath(); ctx.moveTo(p.u - 11, p.v); ctx.lineTo(p.u + 11, p.v);
      ctx.moveTo(p.u, p.v - 11); ctx.lineTo(p.u, p.v + 11); ctx.stroke();
      ctx.fillStyle = '#ffd43b'; ctx.font = 'bold 14px sans-serif';
      ctx.fillText(String(i + 1), p.u + 9, p.v - 9);
    });
    const panel = $('operator-panel');
    panel.hidden = !request;
    if (!request) return;
    const n = request.labels.length;
    const k = this.clicks.length;
    $('op-class').textContent = request.class;
    $('op-frame').textContent = request.frame;
    $('op-progress').textContent = k < n ? `${k + 1} of ${n}` : `all ${n} clicked`;
    $('op-next-label').textContent = k < n ? request.labels[k] : '-';
    $('op-submit').disabled = k !== n || this.busy || !!this.outcome;
    $('op-undo').disabled = k === 0 || !!this.outcome;
    $('op-clear').disabled = k === 0 || !!this.outcome;
    $('op-result').hidden = !this.outcome;
    if (this.outcome) {
      const o = this.outcome;
      const quality = `projection error ${Number(o.projection_error_deg).toFixed(1)} deg, ` +
          `valid edges ${(100 * Number(o.valid_edge_share)).toFixed(0)} %`;
      $('op-quality').textContent = o.proposed
        ? `The robot found this ${request.class} (${quality}). Accept if the outline fits, ` +
          'or Retry to click its points.'
        : o.accepted ? `Tracked: ${quality}. Accept if the outline fits.`
        : 'The tracker rejected these points: retry.';
      $('op-accept').disabled = !o.accepted;
    }
  }
}
