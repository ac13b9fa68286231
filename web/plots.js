// The plots, drawn by uPlot (from web/node_modules via /vendor): the selected run's timeline (which
// class, which action, operator waits, from its event stream) and its time per class, live; and
// the runs compared (success and time per class, from their reports).
import uPlot from 'uplot';

const CLASS_ORDER = ['cover_plate_a', 'cover_plate_b', 'battery_module', 'l_bracket'];
const CLASS_NAMES = {cover_plate_a: 'cover plate A', cover_plate_b: 'cover plate B',
                     battery_module: 'battery module', l_bracket: 'L-shape bracket'};
const CLASS_COLORS = {cover_plate_a: '#8c96a3', cover_plate_b: '#4c9ad6',
                      battery_module: '#2f9e44', l_bracket: '#d9480f'};
// The robot's actions (bt/skills): the ones that run for a while get a colour on the timeline.
const ACTION_COLORS = {NavigateTo: '#1a9b4b', LookAtTable: '#0ca5a5', DetectObject: '#2a6fdb',
                       ComputePose: '#868e96', Grasp: '#f08c00', Place: '#c2255c', GiveUpPart: '#212529'};
const OPERATOR_COLOR = '#e6a100';
const LANES = {operator: 1, action: 2, class: 3};  // y of each lane's centre
const LANE_HALF = 0.38;
const GAP_S = 1e-3;  // an interval ends with a null this much after it, so fills do not run on

const className = (name) => CLASS_NAMES[name] || name;
const sortClasses = (names) => CLASS_ORDER.filter((c) => names.includes(c))
  .concat(names.filter((c) => !CLASS_ORDER.includes(c)).sort());

// Index of the first element of the sorted array `x` that is >= t.
function firstAtOrAfter(x, t) {
  let lo = 0, hi = x.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (x[mid] < t) lo = mid + 1; else hi = mid;
  }
  return lo;
}

function widthOf(element) {
  return Math.max(240, Math.floor(element.clientWidth || 480));
}

// Bars grouped by x: group i of `groups`, series j of `series`, each bar at x = i + offset(j), so
// that uPlot's bar paths (one shared x array) draw them side by side.
function groupedBars(groups, series, valueOf) {
  const n = series.length;
  const width = 0.8 / Math.max(1, n);
  const x = [];
  const ys = series.map(() => []);
  groups.forEach((group, i) => {
    series.forEach((s, j) => {
      x.push(i - 0.4 + width * (j + 0.5));
      ys.forEach((y, k) => y.push(k === j ? valueOf(group, s) : null));
    });
  });
  return [x, ...ys];
}

function barPlot(container, {title, groupsLabel, series, yLabel, yRange}) {
  const bars = uPlot.paths.bars({size: [0.9, 80], align: 0});
  const options = {
    title, width: widthOf(container), height: 190,
    legend: {show: true, live: false},
    cursor: {drag: {x: false, y: false}},
    scales: {x: {time: false, range: (u) => [-0.6, Math.max(0.6, (u.evbGroups || []).length - 0.4)]},
             y: yRange ? {range: yRange} : {range: (u, min, max) => [0, Math.max(1, max * 1.15)]}},
    axes: [
      {label: groupsLabel, splits: (u) => (u.evbGroups || []).map((_, i) => i),
       values: (u, splits) => splits.map((i) => (u.evbGroups || [])[i] ?? '')},
      {label: yLabel, size: 50},
    ],
    series: [{label: ''}, ...series.map((s) => ({label: s.label, fill: s.color, stroke: s.color,
                                                   width: 0, paths: bars, points: {show: false}}))],
  };
  const plot = new uPlot(options, [[], ...series.map(() => [])], container);
  plot.evbGroups = [];
  return plot;
}

// The selected run's timeline and its time per class, built from the run's events.
export class RunPlots {
  constructor(timelineElement, classElement) {
    this.timelineElement = timelineElement;
    this.classElement = classElement;
    this.reset();
    const series = [{label: ''}];
    this.seriesKeys = [];
    const add = (key, label, color, lane) => {
      this.seriesKeys.push({key, lane});
      series.push({label, fill: color, stroke: color, width: 1, points: {show: false},
                   fillTo: lane - LANE_HALF, spanGaps: false});
    };
    for (const c of CLASS_ORDER) add(`class:${c}`, className(c), CLASS_COLORS[c], LANES.class);
    for (const [action, color] of Object.entries(ACTION_COLORS)) add(`action:${action}`, action, color, LANES.action);
    add('operator', 'operator wait', OPERATOR_COLOR, LANES.operator);
    const laneNames = {1: 'operator', 2: 'action', 3: 'class'};
    this.timeline = new uPlot({
      title: 'Timeline (sim time)', width: widthOf(timelineElement), height: 210,
      legend: {show: true, live: false},
      scales: {x: {time: false}, y: {range: [0.4, 3.6]}},
      axes: [{label: 's'}, {splits: () => [1, 2, 3], values: (u, splits) => splits.map((v) => laneNames[v] || ''), size: 70}],
      series,
    }, [[], ...this.seriesKeys.map(() => [])], timelineElement);
    this.classBars = barPlot(classElement, {
      title: 'Time per class', groupsLabel: '', yLabel: 's',
      series: [{label: 'in the class', color: '#4c6ef5'}, {label: 'of which operator wait', color: OPERATOR_COLOR}]});
    this.dirty = false;
    setInterval(() => this.redraw(), 1000);
  }

  reset() {
    this.intervals = [];   // {key, start, end}
    this.open = new Map(); // key -> start
    this.nowS = 0;
    this.dirty = true;
  }

  begin(key, t) { if (!this.open.has(key)) this.open.set(key, t); }

  end(key, t) {
    if (!this.open.has(key)) return;
    this.intervals.push({key, start: this.open.get(key), end: t});
    this.open.delete(key);
  }

  onEvent(event) {
    const t = Number(event.sim_time_s) || 0;
    this.nowS = Math.max(this.nowS, t);
    const d = event.data || {};
    if (event.type === 'status') {
      let key = null;
      const collect = /collect_([a-z0-9_]+?)(?:::\d+)?$/.exec(d.path || '');
      if (d.id === 'SubTree' && collect) key = `class:${collect[1]}`;
      else if (ACTION_COLORS[d.id]) key = `action:${d.id}`;
      if (!key) return;
      if (d.status === 'RUNNING') this.begin(key, t);
      else if (d.prev === 'RUNNING') this.end(key, t);
    } else if (event.type === 'operator') {
      if (d.closed) this.end('operator', t); else this.begin('operator', t);
    } else if (event.type === 'run' && !['running', 'paused'].includes(d.status)) {
      for (const key of [...this.open.keys()]) this.end(key, t);
    } else {
      return;
    }
    this.dirty = true;
  }

  setTime(simTimeS) {
    if (simTimeS > this.nowS + 0.5) { this.nowS = simTimeS; this.dirty = true; }
  }

  // Intervals so far, the open ones up to now.
  all() {
    return this.intervals.concat([...this.open].map(([key, start]) => ({key, start, end: Math.max(start, this.nowS)})));
  }

  redraw() {
    if (!this.dirty) return;
    this.dirty = false;
    const intervals = this.all();
    const xs = new Set([0, this.nowS]);
    for (const i of intervals) { xs.add(i.start); xs.add(i.end); xs.add(i.end + GAP_S); }
    const x = [...xs].sort((a, b) => a - b);
    const byKey = new Map();
    for (const i of intervals) (byKey.get(i.key) || byKey.set(i.key, []).get(i.key)).push(i);
    const data = [x, ...this.seriesKeys.map(({key, lane}) => {
      const values = new Array(x.length).fill(null);
      for (const i of byKey.get(key) || []) {
        for (let k = firstAtOrAfter(x, i.start); k < x.length && x[k] <= i.end; ++k) values[k] = lane + LANE_HALF;
      }
      return values;
    })];
    this.timeline.setData(data);

    // Time per class: its subtree's running time, and the operator's waits within it.
    const waits = intervals.filter((i) => i.key === 'operator');
    const perClass = new Map();
    for (const i of intervals.filter((k) => k.key.startsWith('class:'))) {
      const c = i.key.slice(6);
      const entry = perClass.get(c) || {time: 0, wait: 0};
      entry.time += i.end - i.start;
      for (const w of waits) entry.wait += Math.max(0, Math.min(i.end, w.end) - Math.max(i.start, w.start));
      perClass.set(c, entry);
    }
    const classes = sortClasses([...perClass.keys()]);
    this.classBars.evbGroups = classes.map(className);
    this.classBars.setData(groupedBars(classes, ['time', 'wait'], (c, s) => perClass.get(c)[s]));
  }

  resize() {
    this.timeline.setSize({width: widthOf(this.timelineElement), height: 210});
    this.classBars.setSize({width: widthOf(this.classElement), height: 190});
  }
}

// The runs compared: per run (oldest left), success and mean time of each class, from the reports.
export class RunsComparison {
  constructor(successElement, timeElement) {
    this.successElement = successElement;
    this.timeElement = timeElement;
    const series = CLASS_ORDER.map((c) => ({label: className(c), color: CLASS_COLORS[c]}));
    this.success = barPlot(successElement, {title: 'Success per class, by run', groupsLabel: 'run',
                                            yLabel: '%', yRange: [0, 105], series});
    this.time = barPlot(timeElement, {title: 'Mean time per class, by run', groupsLabel: 'run',
                                      yLabel: 's', series});
  }

  // `runs`: [{id, report}] with the report's summary per class.
  update(runs) {
    const withClasses = runs.filter((r) => r.report && r.report.summary && Object.keys(r.report.summary.classes || {}).length);
    const labels = withClasses.map((r) => String(r.id));
    const value = (field) => (run, c) => {
      const figures = run.report.summary.classes[c];
      if (!figures) return null;
      if (field === 'success') return figures.total ? (100 * figures.placed) / figures.total : null;
      return Number(figures.time_s_mean);
    };
    for (const [plot, field] of [[this.success, 'success'], [this.time, 'time']]) {
      plot.evbGroups = labels;
      plot.setData(groupedBars(withClasses, CLASS_ORDER, value(field)));
    }
  }

  resize() {
    this.success.setSize({width: widthOf(this.successElement), height: 190});
    this.time.setSize({width: widthOf(this.timeElement), height: 190});
  }
}

// For tests: the plots' data as uPlot holds them.
export function plotsHandle(runPlots, comparison) {
  const summary = (u) => ({points: u.data[0].length,
                           values: u.data.slice(1).reduce((n, s) => n + s.filter((v) => v !== null && v !== undefined).length, 0),
                           groups: u.evbGroups || null,
                           canvas: Boolean(u.root.querySelector('canvas'))});
  return {
    timeline: () => summary(runPlots.timeline),
    classBars: () => summary(runPlots.classBars),
    runsSuccess: () => summary(comparison.success),
    runsTime: () => summary(comparison.time),
    intervals: () => runPlots.all(),
  };
}
