// The 3D replay: one plotly scene per run, all on one timeline (scrub, play/pause, speed,
// the mission's events), their cameras kept together. Poses come ready from the report's
// data (cosim/report/kinematics.py); this script only draws them.
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("report-data").textContent).scene;
  if (!data) return;

  function f32(b64) {
    const s = atob(b64), u = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
    return new Float32Array(u.buffer);
  }
  const times = f32(data.times), step = data.step, nFrames = data.frames;
  const runs = data.runs.map(r => Object.assign({}, r, {
    origin: f32(r.origin), arm: f32(r.arm), hubs: f32(r.hubs), axes: f32(r.axes), reference: f32(r.reference)}));

  const point = (a, k, j, n) => [a[(k * n + j) * 3], a[(k * n + j) * 3 + 1], a[(k * n + j) * 3 + 2]];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = a => { const n = Math.hypot(a[0], a[1], a[2]); return [a[0] / n, a[1] / n, a[2] / n]; };

  function lines(points) {   // [[x,y,z] | null] -> {x, y, z} with gaps
    const out = {x: [], y: [], z: []};
    for (const p of points) { for (let c = 0; c < 3; c++) out["xyz"[c]].push(p ? p[c] : null); }
    return out;
  }

  // The vehicle at frame k: body cross, rotor discs, arm chain, end effector, object, body origin.
  function vehicle(r, k) {
    const o = point(r.origin, k, 0, 1), h = [0, 1, 2, 3].map(j => point(r.hubs, k, j, 4));
    const arm = [0, 1, 2, 3].map(j => point(r.arm, k, j, 4)), ee = arm[3];
    const discs = [];
    for (let j = 0; j < 4; j++) {
      const a = point(r.axes, k, j, 4);
      const u = unit(cross(a, Math.abs(a[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0])), v = cross(a, u);
      for (let s = 0; s <= 16; s++) {
        const c = Math.cos(s * Math.PI / 8) * data.rotor_radius, d = Math.sin(s * Math.PI / 8) * data.rotor_radius;
        discs.push([0, 1, 2].map(i => h[j][i] + c * u[i] + d * v[i]));
      }
      discs.push(null);
    }
    const carried = data.pick_up !== null && times[k] >= data.pick_up;
    const object = r.object ? (carried ? ee : r.object) : null;
    return [lines([h[0], h[2], null, h[1], h[3]]), lines(discs), lines([o, ...arm]), lines([ee]),
            lines(object ? [object] : [null]), lines([o])];
  }

  function box(lo, hi) {
    const x = [lo[0], hi[0], hi[0], lo[0], lo[0], hi[0], hi[0], lo[0]];
    const y = [lo[1], lo[1], hi[1], hi[1], lo[1], lo[1], hi[1], hi[1]];
    const z = [lo[2], lo[2], lo[2], lo[2], hi[2], hi[2], hi[2], hi[2]];
    return {type: "mesh3d", x, y, z, i: [7, 0, 0, 0, 4, 4, 6, 6, 4, 0, 3, 2], j: [3, 4, 1, 2, 5, 6, 5, 2, 0, 1, 6, 3],
            k: [0, 7, 2, 3, 6, 7, 1, 1, 5, 5, 7, 6], color: "#8c8c8c", opacity: 0.6, name: "obstacle", hoverinfo: "name"};
  }

  const [lo, hi] = data.bounds;
  const views = [];
  const container = document.getElementById("replay-views");
  // Every view's div first, so each is plotted at its final size.
  const divs = runs.map((r, n) => {
    const div = document.createElement("div");
    div.className = "replay-view";
    div.id = "replay-" + n;
    container.appendChild(div);
    return div;
  });
  runs.forEach((r, n) => {
    const div = divs[n];
    const path = a => { const p = []; for (let k = 0; k < nFrames; k++) p.push(point(a, k, 0, 1)); return lines(p); };
    const fixed = [
      Object.assign({type: "mesh3d", i: [0, 0], j: [1, 2], k: [2, 3], color: "#d9d2c3", opacity: 0.5, name: "floor",
                     hoverinfo: "name"}, {x: [lo[0], hi[0], hi[0], lo[0]], y: [lo[1], lo[1], hi[1], hi[1]], z: [0, 0, 0, 0]}),
      ...data.obstacles.map(b => box(b[0], b[1])),
      Object.assign({type: "scatter3d", mode: "lines", name: "reference", line: {color: "black", width: 2, dash: "dash"}},
                    path(r.reference)),
      Object.assign({type: "scatter3d", mode: "lines", name: "flown", line: {color: r.colour, width: 3}, opacity: 0.5},
                    path(r.origin)),
    ];
    const styles = [
      {mode: "lines", name: "body", line: {color: "#333333", width: 7}},
      {mode: "lines", name: "rotors", line: {color: r.colour, width: 4}},
      {mode: "lines+markers", name: "arm", line: {color: "#555555", width: 9}, marker: {size: 3, color: "#222222"}},
      {mode: "markers", name: "end effector", marker: {size: 5, color: r.colour, symbol: "diamond"}},
      {mode: "markers", name: "object", marker: {size: 6, color: "#ff8c00", symbol: "square"}},
      {mode: "markers", name: "body origin", marker: {size: 4, color: "#000000"}},
    ];
    const moving = vehicle(r, 0).map((xyz, i) => Object.assign({type: "scatter3d", showlegend: false}, styles[i], xyz));
    const first = fixed.length;
    const title = r.status === "completed" ? r.label :
      `${r.label}: ${r.status.toUpperCase()} at ${r.until.toFixed(3)} s (${r.reason})`;
    const span = [0, 1, 2].map(c => hi[c] - lo[c]), big = Math.max(...span);
    const layout = {
      // below the strip plotly's tool bar takes in the top right corner (about 30 px), over the
      // scene's top: a taller margin changes the view's proportions, and the x-y scale with them
      title: {text: title, font: {size: 14, color: r.status === "completed" ? "#222" : "#b00"},
              yref: "container", y: 1, yanchor: "top", pad: {t: 36}, x: 0.01, xanchor: "left"},
      margin: {l: 0, r: 0, t: 36, b: 0}, showlegend: false, uirevision: "replay",
      scene: {xaxis: {range: [lo[0], hi[0]], title: "x (m)"}, yaxis: {range: [lo[1], hi[1]], title: "y (m)"},
              zaxis: {range: [lo[2], hi[2]], title: "z (m)"}, aspectmode: "manual",
              aspectratio: {x: span[0] / big * 1.5, y: span[1] / big * 1.5, z: span[2] / big * 1.5},
              camera: {eye: {x: 0.75, y: -1.0, z: 0.5}}}};   // near enough to see the arm
    views.push({div, run: r, first, count: moving.length});
    Plotly.newPlot(div, [...fixed, ...moving], layout, {responsive: true, displaylogo: false});
  });

  // Cameras together: turning one view turns the others.
  let syncing = false;
  // (a drag reports "scene.camera", code may set a part of it such as "scene.camera.eye")
  views.forEach(v => v.div.on("plotly_relayout", e => {
    if (syncing || !Object.keys(e).some(k => k.startsWith("scene.camera"))) return;
    const camera = JSON.parse(JSON.stringify(v.div.layout.scene.camera));
    syncing = true;
    Promise.all(views.filter(w => w !== v).map(w => Plotly.relayout(w.div, {"scene.camera": camera})))
      .finally(() => { syncing = false; });
  }));

  const slider = document.getElementById("replay-time"), label = document.getElementById("replay-clock");
  const play = document.getElementById("replay-play"), speed = document.getElementById("replay-speed");
  slider.max = nFrames - 1;
  let current = 0;
  function show(k) {
    current = Math.max(0, Math.min(nFrames - 1, k | 0));
    slider.value = current;
    label.textContent = times[current].toFixed(2) + " s";
    const drawn = views.map(v => {
      const traces = vehicle(v.run, current);
      const idx = traces.map((_, i) => v.first + i);
      return Plotly.restyle(v.div, {x: traces.map(t => t.x), y: traces.map(t => t.y), z: traces.map(t => t.z)}, idx);
    });
    return Promise.all(drawn).then(() => { document.body.dataset.replayFrame = current; });
  }
  slider.addEventListener("input", () => show(+slider.value));

  let playing = false, last = null, clock = 0;
  function tick(now) {
    if (!playing) return;
    if (last !== null) clock += (now - last) / 1000 * (+speed.value);
    last = now;
    const k = Math.floor(clock / step + 1e-6);
    if (k >= nFrames - 1) { show(nFrames - 1); toggle(); return; }
    if (k !== current) show(k);
    requestAnimationFrame(tick);
  }
  function toggle() {
    playing = !playing;
    play.textContent = playing ? "pause" : "play";
    if (playing) { if (current >= nFrames - 1) current = 0; clock = times[current]; last = null; requestAnimationFrame(tick); }
  }
  play.addEventListener("click", toggle);

  // The events: a tick on the timeline and a button that jumps there.
  const marks = document.getElementById("replay-events"), list = document.getElementById("replay-event-list");
  const end = times[nFrames - 1] || 1;
  data.events.forEach(e => {
    if (e.time > end) return;
    const tick = document.createElement("span");
    tick.className = "event-tick";
    tick.style.left = (100 * e.time / end) + "%";
    tick.title = `${e.time} s: ${e.label}`;
    marks.appendChild(tick);
    const b = document.createElement("button");
    b.textContent = `${e.time} s: ${e.label}`;
    b.addEventListener("click", () => show(Math.round(e.time / step)));
    list.appendChild(b);
  });
  window.uamReplay = {show, times, step, views: views.map(v => v.div)};
  show(0);
})();
