// shoal replay: draws one run from the data embedded in the page.
//
// Coordinates: the run's are north-east-down (x, y, z; z = depth, m). The
// plan view is drawn as the PNG plots draw it (x to the right, y up) and
// depth downwards; the view is orthographic, so the scale bar holds for
// any direction in the screen's plane. Depth may be drawn exaggerated
// (the "depth drawn" control; the axis and the heads-up line say so).
(function () {
  "use strict";

  const D = JSON.parse(document.getElementById("shoal-data").textContent);
  const FIELDS = D.frames.fields.length;
  const A = D.agents;
  const NF = D.frames.count;
  const T = D.frames.t;
  const V = decode(D.frames.data);
  const [X, Y, Z, EX, EY, EZ, PHI, THETA, PSI] = [0, 1, 2, 3, 4, 5, 6, 7, 8];

  /** base64 of little-endian f32 -> Float32Array. */
  function decode(b64) {
    const s = atob(b64);
    const bytes = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
    const view = new DataView(bytes.buffer);
    const out = new Float32Array(bytes.length / 4);
    for (let i = 0; i < out.length; i++) out[i] = view.getFloat32(4 * i, true);
    return out;
  }

  function at(f, a, k) {
    return V[(f * A + a) * FIELDS + k];
  }

  // ---------------------------------------------------------------- scene
  const bounds = { lo: [Infinity, Infinity, Infinity], hi: [-Infinity, -Infinity, -Infinity] };
  for (let f = 0; f < NF; f++) {
    for (let a = 0; a < A; a++) {
      for (let k = 0; k < 3; k++) {
        const p = at(f, a, k);
        const q = p - at(f, a, EX + k); // formation point
        if (!Number.isFinite(p) || !Number.isFinite(q)) continue; // a diverged run's last rows
        bounds.lo[k] = Math.min(bounds.lo[k], p, q);
        bounds.hi[k] = Math.max(bounds.hi[k], p, q);
      }
    }
  }
  const span = [0, 1, 2].map((k) => bounds.hi[k] - bounds.lo[k]);
  const horizontal = Math.max(span[0], span[1], 1e-9);
  const surfaceDepth = Math.min(0, bounds.lo[2]);
  // Depth exaggerations offered; the default draws the water column
  // (surface to the deepest point) at least a fifth as tall as the
  // scene is wide.
  const EXAGGERATIONS = [1, 2, 5, 10, 20, 50, 100];
  const column = bounds.hi[2] - surfaceDepth;
  let exaggeration = 1;
  if (D.spatial && column > 0) {
    exaggeration = EXAGGERATIONS.find((e) => e * column >= 0.2 * horizontal) || 100;
  }

  const scene = document.getElementById("scene");
  const sctx = scene.getContext("2d");
  const errplot = document.getElementById("errplot");
  const ectx = errplot.getContext("2d");
  const slider = document.getElementById("slider");
  const playButton = document.getElementById("play");
  const speedSelect = document.getElementById("speed");
  const clock = document.getElementById("clock");
  const hud = document.getElementById("hud");
  const show = {
    trails: document.getElementById("show-trails"),
    formation: document.getElementById("show-formation"),
    surface: document.getElementById("show-surface"),
    trailLength: document.getElementById("trail-length"),
  };

  const PRESETS = {
    "3d": { az: -0.65, el: 0.55 },
    plan: { az: 0, el: Math.PI / 2 },
    xz: { az: 0, el: 0 },
    yz: { az: -Math.PI / 2, el: 0 },
  };
  // zoom and pan are relative to the fit of the last reset: the scene's
  // box fills 88 % of the canvas, centred (`fit` px per m, `fitX`, `fitY`
  // the box centre's offset in CSS px).
  const camera = { az: 0, el: 0, zoom: 1, panX: 0, panY: 0, fit: 0, fitX: 0, fitY: 0 };
  function resetCamera(preset) {
    const p = PRESETS[preset || (D.spatial ? "3d" : "plan")];
    Object.assign(camera, { az: p.az, el: p.el, zoom: 1, panX: 0, panY: 0, fit: 0, fitX: 0, fitY: 0 });
  }

  const LEADER = "#c62828";
  const FORMATION = "#37474f";
  const PALETTE = ["#1565c0", "#2e7d32", "#ef6c00", "#6a1b9a", "#00838f", "#ad1457",
    "#558b2f", "#4e342e", "#283593", "#00695c"];
  const manyColours = A - 1 > PALETTE.length;
  function colour(a) {
    return a === 0 ? LEADER : manyColours ? "#1565c0" : PALETTE[(a - 1) % PALETTE.length];
  }

  resetCamera();

  let frame = 0;
  let W = 0;
  let H = 0;
  let proj = null;

  function fitCanvas(c) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(c.clientWidth * dpr));
    const h = Math.max(1, Math.round(c.clientHeight * dpr));
    if (c.width !== w || c.height !== h) {
      c.width = w;
      c.height = h;
    }
    return dpr;
  }

  /** The projection of the current camera: world (NED, m) -> canvas px. */
  function projection() {
    const dpr = fitCanvas(scene);
    W = scene.width;
    H = scene.height;
    const c = [(bounds.lo[0] + bounds.hi[0]) / 2, (bounds.lo[1] + bounds.hi[1]) / 2,
      -exaggeration * (surfaceDepth + bounds.hi[2]) / 2];
    const ca = Math.cos(camera.az);
    const sa = Math.sin(camera.az);
    const ce = Math.cos(camera.el);
    const se = Math.sin(camera.el);
    if (!camera.fit) {
      // Project the box's corners at 1 px per m and fit them.
      let [x0, x1, y0, y1] = [Infinity, -Infinity, Infinity, -Infinity];
      for (const x of [bounds.lo[0], bounds.hi[0]]) {
        for (const y of [bounds.lo[1], bounds.hi[1]]) {
          for (const z of [surfaceDepth, bounds.hi[2]]) {
            const dx = x - c[0];
            const dy = y - c[1];
            const dz = -z * exaggeration - c[2];
            const u = dx * ca - dy * sa;
            const v = -((dx * sa + dy * ca) * se + dz * ce);
            [x0, x1, y0, y1] = [Math.min(x0, u), Math.max(x1, u), Math.min(y0, v), Math.max(y1, v)];
          }
        }
      }
      const fit = 0.88 * Math.min(W / Math.max(x1 - x0, 1e-9), H / Math.max(y1 - y0, 1e-9));
      camera.fit = fit / dpr;
      camera.fitX = (-(x0 + x1) / 2) * camera.fit;
      camera.fitY = (-(y0 + y1) / 2) * camera.fit;
    }
    const s = camera.zoom * camera.fit * dpr;
    const ox = W / 2 + (camera.panX + camera.fitX * camera.zoom) * dpr;
    const oy = H / 2 + (camera.panY + camera.fitY * camera.zoom) * dpr;
    return {
      s,
      dpr,
      // A point (x, y, z NED).
      p(x, y, z) {
        const dx = x - c[0];
        const dy = y - c[1];
        const dz = -z * exaggeration - c[2];
        const xr = dx * ca - dy * sa;
        const yr = dx * sa + dy * ca;
        return [ox + s * xr, oy - s * (yr * se + dz * ce)];
      },
      // A direction (NED), drawn without exaggeration: screen px per metre.
      d(x, y, z) {
        const xr = x * ca - y * sa;
        const yr = x * sa + y * ca;
        return [s * xr, -s * (yr * se - z * ce)];
      },
    };
  }

  /** Body axes x_b, y_b in NED from roll, pitch, yaw (ZYX). */
  function bodyAxes(phi, theta, psi) {
    const [cf, sf, ct, st, cp, sp] = [Math.cos(phi), Math.sin(phi), Math.cos(theta),
      Math.sin(theta), Math.cos(psi), Math.sin(psi)];
    return [
      [cp * ct, sp * ct, -st],
      [cp * st * sf - sp * cf, sp * st * sf + cp * cf, ct * sf],
    ];
  }

  function niceStep(range, count) {
    const raw = range / Math.max(count, 1);
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const r = raw / mag;
    return (r < 1.5 ? 1 : r < 3.5 ? 2 : r < 7.5 ? 5 : 10) * mag;
  }

  function fmt(v) {
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(1);
    return String(Math.round(v * 1000) / 1000);
  }

  /** Multiples of `step` within [lo, hi]. */
  function ticks(lo, hi, step) {
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(v);
    return out;
  }

  function drawSurface(ctx, P) {
    // The grid covers the scene's box exactly (its border at the box's
    // edges, lines at round values inside), so a reset fits it too.
    const step = niceStep(horizontal, 8);
    const [x0, x1, y0, y1] = [bounds.lo[0], bounds.hi[0], bounds.lo[1], bounds.hi[1]];
    const xs = ticks(x0, x1, step);
    const ys = ticks(y0, y1, step);
    const z = 0; // the sea surface (the plane of motion for planar runs)
    ctx.strokeStyle = D.spatial ? "#b3d4ec" : "#e3e7eb";
    ctx.lineWidth = P.dpr;
    ctx.beginPath();
    for (const x of [x0, ...xs, x1]) {
      const a = P.p(x, y0, z);
      const b = P.p(x, y1, z);
      ctx.moveTo(a[0], a[1]);
      ctx.lineTo(b[0], b[1]);
    }
    for (const y of [y0, ...ys, y1]) {
      const a = P.p(x0, y, z);
      const b = P.p(x1, y, z);
      ctx.moveTo(a[0], a[1]);
      ctx.lineTo(b[0], b[1]);
    }
    ctx.stroke();
    // Tick labels along two edges of the grid.
    ctx.fillStyle = "#5b6470";
    ctx.font = `${11 * P.dpr}px sans-serif`;
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    for (const x of xs) {
      const q = P.p(x, y0, z);
      ctx.fillText(fmt(x), q[0], q[1] + 3 * P.dpr);
    }
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    for (const y of ys) {
      const q = P.p(x0, y, z);
      ctx.fillText(fmt(y), q[0] - 4 * P.dpr, q[1]);
    }
    const xl = P.p((x0 + x1) / 2, y0, z);
    const yl = P.p(x0, (y0 + y1) / 2, z);
    ctx.fillStyle = "#1b1f24";
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    ctx.fillText("x (m)", xl[0], xl[1] + 17 * P.dpr);
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    ctx.fillText("y (m)", yl[0] - 44 * P.dpr, yl[1]);
    if (D.spatial) {
      // The depth axis at the grid's corner, from the surface down.
      const zmax = Math.max(bounds.hi[2], 1e-9);
      const zs = niceStep(zmax, 4);
      const top = P.p(x0, y0, 0);
      const bottom = P.p(x0, y0, zmax);
      ctx.strokeStyle = "#5b6470";
      ctx.beginPath();
      ctx.moveTo(top[0], top[1]);
      ctx.lineTo(bottom[0], bottom[1]);
      ctx.stroke();
      ctx.fillStyle = "#5b6470";
      ctx.textAlign = "right";
      ctx.textBaseline = "middle";
      for (const d of ticks(zs, zmax, zs)) {
        const q = P.p(x0, y0, d);
        ctx.fillText(fmt(d), q[0] - 4 * P.dpr, q[1]);
      }
      ctx.fillStyle = "#1b1f24";
      ctx.textAlign = "left";
      ctx.textBaseline = "top";
      const label = exaggeration === 1 ? "depth (m)" : `depth (m, drawn ×${exaggeration})`;
      ctx.fillText(label, bottom[0] + 4 * P.dpr, bottom[1] + 4 * P.dpr);
    }
  }

  // Followers drawn per path of BATCH: one path of thousands of shapes
  // rasterises several times slower than these (measured in Chromium).
  const BATCH = 32;
  function inBatches(ctx, add, finish) {
    for (let a = 1; a < A; a += BATCH) {
      ctx.beginPath();
      for (let b = a; b < Math.min(A, a + BATCH); b++) add(b);
      finish();
    }
  }

  function drawTrails(ctx, P) {
    const frac = parseFloat(show.trailLength.value);
    const t0 = T[frame] - frac * (T[NF - 1] - T[0]);
    let f0 = frame;
    while (f0 > 0 && T[f0 - 1] >= t0) f0--;
    if (f0 === frame) return;
    const stroke = (a) => {
      let q = P.p(at(f0, a, X), at(f0, a, Y), at(f0, a, Z));
      ctx.moveTo(q[0], q[1]);
      for (let f = f0 + 1; f <= frame; f++) {
        q = P.p(at(f, a, X), at(f, a, Y), at(f, a, Z));
        ctx.lineTo(q[0], q[1]);
      }
    };
    // The leader's first and dashed: followers on its path stay visible.
    ctx.strokeStyle = LEADER;
    ctx.lineWidth = 1.5 * P.dpr;
    ctx.setLineDash([6 * P.dpr, 4 * P.dpr]);
    ctx.beginPath();
    stroke(0);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.lineWidth = (manyColours ? 1 : 1.2) * P.dpr;
    if (manyColours) {
      // Opaque and pale: alpha over thousands of crossing lines costs
      // more than it shows.
      ctx.strokeStyle = "#a9c4e4";
      inBatches(ctx, (a) => stroke(a), () => ctx.stroke());
    } else {
      ctx.globalAlpha = 0.8;
      for (let a = 1; a < A; a++) {
        ctx.strokeStyle = colour(a);
        ctx.beginPath();
        stroke(a);
        ctx.stroke();
      }
    }
    ctx.globalAlpha = 1;
  }

  function drawFormation(ctx, P) {
    const r = Math.max(2.5, Math.min(5, 400 / Math.sqrt(A))) * P.dpr;
    ctx.strokeStyle = FORMATION;
    ctx.lineWidth = P.dpr;
    inBatches(ctx, (a) => {
      const q = P.p(at(frame, a, X) - at(frame, a, EX), at(frame, a, Y) - at(frame, a, EY),
        at(frame, a, Z) - at(frame, a, EZ));
      ctx.moveTo(q[0] + r, q[1]);
      ctx.arc(q[0], q[1], r, 0, 2 * Math.PI);
    }, () => ctx.stroke());
  }

  /** One hull: a flat triangle in the body x-y plane, nose forward. */
  function hullPath(ctx, P, a, length) {
    const q = P.p(at(frame, a, X), at(frame, a, Y), at(frame, a, Z));
    const [xb, yb] = bodyAxes(at(frame, a, PHI), at(frame, a, THETA), at(frame, a, PSI));
    const f = P.d(xb[0], xb[1], xb[2]);
    const sd = P.d(yb[0], yb[1], yb[2]);
    const m = length / P.s; // metres drawn
    const half = m / 2;
    const wing = m / 6;
    ctx.moveTo(q[0] + f[0] * half, q[1] + f[1] * half);
    ctx.lineTo(q[0] - f[0] * half + sd[0] * wing, q[1] - f[1] * half + sd[1] * wing);
    ctx.lineTo(q[0] - f[0] * half * 0.6, q[1] - f[1] * half * 0.6);
    ctx.lineTo(q[0] - f[0] * half - sd[0] * wing, q[1] - f[1] * half - sd[1] * wing);
    ctx.closePath();
  }

  function drawHulls(ctx, P) {
    const length = Math.max(9, Math.min(22, 900 / Math.sqrt(A))) * P.dpr;
    ctx.lineWidth = 0.8 * P.dpr;
    ctx.strokeStyle = "#ffffff";
    if (manyColours) {
      ctx.fillStyle = colour(1);
      inBatches(ctx, (a) => hullPath(ctx, P, a, length), () => ctx.fill());
    } else {
      for (let a = 1; a < A; a++) {
        ctx.fillStyle = colour(a);
        ctx.beginPath();
        hullPath(ctx, P, a, length);
        ctx.fill();
        ctx.stroke();
      }
    }
    // The leader as an outline, larger: a follower on it shows through.
    ctx.strokeStyle = LEADER;
    ctx.lineWidth = 2 * P.dpr;
    ctx.beginPath();
    hullPath(ctx, P, 0, length * 1.6);
    ctx.stroke();
  }

  function drawScaleBar(ctx, P) {
    const target = 120 * P.dpr;
    const m = niceStep(target / P.s, 1);
    const len = m * P.s;
    const x = 14 * P.dpr;
    const y = H - 16 * P.dpr;
    ctx.strokeStyle = "#1b1f24";
    ctx.lineWidth = 2 * P.dpr;
    ctx.beginPath();
    ctx.moveTo(x, y);
    ctx.lineTo(x + len, y);
    ctx.moveTo(x, y - 4 * P.dpr);
    ctx.lineTo(x, y + 4 * P.dpr);
    ctx.moveTo(x + len, y - 4 * P.dpr);
    ctx.lineTo(x + len, y + 4 * P.dpr);
    ctx.stroke();
    ctx.fillStyle = "#1b1f24";
    ctx.font = `${11 * P.dpr}px sans-serif`;
    ctx.textAlign = "left";
    ctx.textBaseline = "bottom";
    const note = camera.el === Math.PI / 2 || exaggeration === 1 ? "" : " (horizontal)";
    ctx.fillText(`${fmt(m)} m${note}`, x, y - 6 * P.dpr);
  }

  function drawTriad(ctx, P) {
    const o = [W - 46 * P.dpr, H - 46 * P.dpr];
    const L = 30 * P.dpr;
    const axes = [["x", [1, 0, 0]], ["y", [0, 1, 0]], ["depth", [0, 0, 1]]];
    ctx.font = `${11 * P.dpr}px sans-serif`;
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    for (const [name, v] of axes) {
      if (name === "depth" && !D.spatial) continue;
      const d = P.d(v[0], v[1], v[2]);
      const n = Math.hypot(d[0], d[1]) / P.s;
      if (n < 0.05) continue; // seen end on
      const e = [o[0] + (d[0] / P.s) * L, o[1] + (d[1] / P.s) * L];
      ctx.strokeStyle = "#1b1f24";
      ctx.lineWidth = 1.5 * P.dpr;
      ctx.beginPath();
      ctx.moveTo(o[0], o[1]);
      ctx.lineTo(e[0], e[1]);
      ctx.stroke();
      ctx.fillStyle = "#1b1f24";
      ctx.fillText(name, o[0] + (d[0] / P.s) * (L + 10 * P.dpr), o[1] + (d[1] / P.s) * (L + 10 * P.dpr));
    }
  }

  function frameError(f) {
    let worst = 0;
    for (let a = 1; a < A; a++) {
      worst = Math.max(worst, Math.hypot(at(f, a, EX), at(f, a, EY), at(f, a, EZ)));
    }
    return worst;
  }

  function drawScene() {
    const P = projection();
    proj = P;
    const ctx = sctx;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, W, H);
    if (show.surface.checked) drawSurface(ctx, P);
    if (show.trails.checked) drawTrails(ctx, P);
    if (show.formation.checked) drawFormation(ctx, P);
    drawHulls(ctx, P);
    drawScaleBar(ctx, P);
    drawTriad(ctx, P);
    const depth = D.spatial ? `, leader depth ${fmt(at(frame, 0, Z))} m` : "";
    hud.textContent = `t = ${T[frame].toFixed(2)} s, max follower error ${fmt(frameError(frame))} m${depth}`;
  }

  // ------------------------------------------------------ error vs time
  const E = D.error;
  const positive = E.lo.filter((v) => v > 0);
  const eMax = Math.max(...E.hi.filter((v) => Number.isFinite(v)), 1e-12);
  // Log scale when the error spans more than two decades (zeros drawn at
  // the bottom), as it does when a run settles.
  const smallest = positive.length ? Math.min(...positive) : 0;
  const logScale = smallest > 0 && eMax / smallest > 100;
  const eMin = logScale ? Math.max(smallest, eMax * 1e-9) : 0;
  const tEnd = Math.max(D.t_end || T[NF - 1], T[NF - 1], 1e-9);

  function drawError() {
    const dpr = fitCanvas(errplot);
    const w = errplot.width;
    const h = errplot.height;
    const ctx = ectx;
    const m = { l: 70 * dpr, r: 20 * dpr, t: 20 * dpr, b: 34 * dpr };
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, w, h);
    const px = (t) => m.l + ((w - m.l - m.r) * t) / tEnd;
    const py = logScale
      ? (v) => {
        const u = (Math.log10(Math.max(v, eMin)) - Math.log10(eMin)) /
          Math.max(Math.log10(eMax) - Math.log10(eMin), 1e-12);
        return h - m.b - (h - m.t - m.b) * u;
      }
      : (v) => h - m.b - ((h - m.t - m.b) * v) / eMax;
    ctx.font = `${11 * dpr}px sans-serif`;
    // Axes and ticks.
    ctx.strokeStyle = "#d5dbe1";
    ctx.fillStyle = "#5b6470";
    ctx.lineWidth = dpr;
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    const yTicks = [];
    if (logScale) {
      for (let k = Math.ceil(Math.log10(eMin)); k <= Math.floor(Math.log10(eMax)); k++) {
        yTicks.push(Math.pow(10, k));
      }
    } else {
      const st = niceStep(eMax, 4);
      for (let v = 0; v <= eMax + st / 2; v += st) yTicks.push(v);
    }
    for (const v of yTicks) {
      ctx.beginPath();
      ctx.moveTo(m.l, py(v));
      ctx.lineTo(w - m.r, py(v));
      ctx.stroke();
      ctx.fillText(logScale ? `1e${Math.round(Math.log10(v))}` : fmt(v), m.l - 4 * dpr, py(v));
    }
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    const ts = niceStep(tEnd, 8);
    for (let t = 0; t <= tEnd + ts / 2; t += ts) {
      ctx.fillText(fmt(t), px(t), h - m.b + 4 * dpr);
    }
    ctx.fillStyle = "#1b1f24";
    ctx.fillText("t (s)", (m.l + w - m.r) / 2, h - 16 * dpr);
    ctx.textAlign = "left";
    ctx.fillText(E.label + (logScale ? ", log scale" : ""), m.l, 3 * dpr);
    // The min/max band over each bucket, then its upper edge.
    ctx.fillStyle = "rgba(21, 101, 192, 0.25)";
    ctx.beginPath();
    for (let i = 0; i < E.t.length; i++) ctx.lineTo(px(E.t[i]), py(E.hi[i]));
    for (let i = E.t.length - 1; i >= 0; i--) ctx.lineTo(px(E.t[i]), py(E.lo[i]));
    ctx.closePath();
    ctx.fill();
    ctx.strokeStyle = "#1565c0";
    ctx.lineWidth = 1.2 * dpr;
    ctx.beginPath();
    for (let i = 0; i < E.t.length; i++) ctx.lineTo(px(E.t[i]), py(E.hi[i]));
    ctx.stroke();
    // Now.
    ctx.strokeStyle = LEADER;
    ctx.lineWidth = 1.5 * dpr;
    ctx.beginPath();
    ctx.moveTo(px(T[frame]), m.t);
    ctx.lineTo(px(T[frame]), h - m.b);
    ctx.stroke();
  }

  function draw() {
    drawScene();
    drawError();
    slider.value = String(frame);
    clock.textContent = `t = ${T[frame].toFixed(2)} s of ${fmt(tEnd)} s · frame ${frame + 1}/${NF}`;
  }

  // ------------------------------------------------------------ controls
  slider.max = String(NF - 1);
  slider.addEventListener("input", () => {
    frame = Number(slider.value);
    simTime = T[frame];
    draw();
  });
  const SPEEDS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000];
  const wanted = tEnd / 30; // the whole run in about 30 s
  let best = SPEEDS[0];
  for (const s of SPEEDS) if (Math.abs(Math.log(s / wanted)) < Math.abs(Math.log(best / wanted))) best = s;
  for (const s of SPEEDS) {
    const o = document.createElement("option");
    o.value = String(s);
    o.textContent = `${s}× (sim s per s)`;
    if (s === best) o.selected = true;
    speedSelect.appendChild(o);
  }
  const exSelect = document.getElementById("exaggeration");
  for (const e of EXAGGERATIONS) {
    const o = document.createElement("option");
    o.value = String(e);
    o.textContent = e === 1 ? "to scale" : `×${e}`;
    if (e === exaggeration) o.selected = true;
    exSelect.appendChild(o);
  }
  if (!D.spatial) document.getElementById("exaggeration-box").hidden = true;
  exSelect.addEventListener("change", () => {
    exaggeration = Number(exSelect.value);
    camera.fit = 0;
    draw();
  });
  for (const k of ["trails", "formation", "surface", "trailLength"]) {
    show[k].addEventListener("change", draw);
  }

  let playing = false;
  let simTime = T[0];
  let last = 0;
  function tick(now) {
    if (!playing) return;
    const dt = last ? (now - last) / 1000 : 0;
    last = now;
    simTime += dt * Number(speedSelect.value);
    while (frame < NF - 1 && T[frame + 1] <= simTime) frame++;
    draw();
    if (frame >= NF - 1) {
      setPlaying(false);
      return;
    }
    requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    playing = on;
    playButton.innerHTML = on ? "&#10074;&#10074;" : "&#9654;";
    playButton.setAttribute("aria-label", on ? "pause" : "play");
    if (on) {
      if (frame >= NF - 1) {
        frame = 0;
        simTime = T[0];
      }
      last = 0;
      requestAnimationFrame(tick);
    }
  }
  playButton.addEventListener("click", () => setPlaying(!playing));
  document.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLSelectElement || e.target instanceof HTMLInputElement && e.target.type !== "range") return;
    if (e.key === " ") {
      setPlaying(!playing);
      e.preventDefault();
    } else if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
      frame = Math.min(NF - 1, Math.max(0, frame + (e.key === "ArrowRight" ? 1 : -1)));
      simTime = T[frame];
      draw();
      e.preventDefault();
    }
  });

  // Orbit, pan, zoom.
  let drag = null;
  scene.addEventListener("contextmenu", (e) => e.preventDefault());
  scene.addEventListener("pointerdown", (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
    scene.setPointerCapture(e.pointerId);
  });
  scene.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x;
    const dy = e.clientY - drag.y;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) {
      camera.panX += dx;
      camera.panY += dy;
    } else {
      camera.az -= dx * 0.008;
      camera.el = Math.max(-Math.PI / 2, Math.min(Math.PI / 2, camera.el + dy * 0.008));
    }
    drawScene();
  });
  scene.addEventListener("pointerup", () => { drag = null; });
  scene.addEventListener("wheel", (e) => {
    e.preventDefault();
    const k = Math.exp(-e.deltaY * 0.0015);
    // Zoom about the pointer.
    const r = scene.getBoundingClientRect();
    // The screen point under the pointer stays put.
    const ox = camera.panX + camera.fitX * camera.zoom;
    const oy = camera.panY + camera.fitY * camera.zoom;
    const mx = e.clientX - r.left - r.width / 2 - ox;
    const my = e.clientY - r.top - r.height / 2 - oy;
    camera.zoom *= k;
    camera.panX = ox - mx * (k - 1) - camera.fitX * camera.zoom;
    camera.panY = oy - my * (k - 1) - camera.fitY * camera.zoom;
    drawScene();
  }, { passive: false });
  scene.addEventListener("dblclick", () => { resetCamera(); drawScene(); });
  document.getElementById("reset").addEventListener("click", () => { resetCamera(); drawScene(); });
  for (const [id, p] of [["view-3d", "3d"], ["view-plan", "plan"], ["view-xz", "xz"], ["view-yz", "yz"]]) {
    document.getElementById(id).addEventListener("click", () => { resetCamera(p); drawScene(); });
  }
  window.addEventListener("resize", () => {
    camera.fit = 0;
    draw();
  });

  // ---------------------------------------------------------- the texts
  document.title = `shoal replay: ${D.scenario}`;
  document.getElementById("title").textContent = `${D.scenario}: law ${D.law}, ${D.vehicle}, ${D.n_followers} followers`;
  document.getElementById("subtitle").textContent = D.description || "";
  const legend = document.getElementById("legend");
  const item = (col, text, hollow) => {
    const li = document.createElement("li");
    const sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = hollow ? "transparent" : col;
    if (hollow) sw.style.border = `1.5px solid ${col}`;
    li.appendChild(sw);
    li.appendChild(document.createTextNode(text));
    legend.appendChild(li);
  };
  item(LEADER, "leader (virtual, outline; trail dashed)", true);
  if (manyColours) item(colour(1), `followers (${A - 1} drawn)`);
  else for (let a = 1; a < A; a++) item(colour(a), `follower ${a}`);
  item(FORMATION, "formation points (leader + offset)", true);
  const attitudeNote = {
    attitude: "Hulls are drawn with the vehicle's roll, pitch and yaw.",
    heading: "Hulls point along the vehicle's heading ψ.",
    course: "Hulls point along the velocity (the course: this time series has no attitude).",
  }[D.attitude];
  const facts = document.getElementById("facts");
  const fact = (k, v) => {
    const dt = document.createElement("dt");
    dt.textContent = k;
    const dd = document.createElement("dd");
    dd.textContent = v;
    facts.appendChild(dt);
    facts.appendChild(dd);
  };
  fact("status", `${D.status}${D.complete ? "" : " (incomplete)"}`);
  fact("leader", String(D.leader));
  fact("h", `${D.h} s`);
  fact("duration", `${D.duration} s`);
  fact("records", `${D.records}`);
  fact("frames", `${NF}`);
  document.getElementById("notes").textContent =
    `${attitudeNote} Hulls are symbols of fixed screen size, not to scale. ` +
    `Frames: every record up to ${D.frames.count} (and the last); the error curve keeps every ` +
    "record's value as a min/max band.";

  // -------------------------------------------------------------- start
  const hash = new URLSearchParams(location.hash.slice(1));
  if (hash.has("frame")) frame = Math.min(NF - 1, Math.max(0, Number(hash.get("frame")) || 0));
  simTime = T[frame];
  draw();

  if (hash.has("selftest")) {
    try {
      selftest();
    } catch (e) {
      window.shoalErrors.push(String(e));
      const pre = document.getElementById("selftest");
      pre.textContent = JSON.stringify({ errors: window.shoalErrors });
      pre.hidden = false;
    }
  }

  /** Draws two times through the slider and times frames; writes JSON. */
  function selftest() {
    const out = { frames: NF, agents: A, records: D.records };
    const pixels = () => sctx.getImageData(0, 0, W, H).data;
    frame = 0;
    draw();
    const p0 = pixels();
    let ink = 0;
    for (let i = 0; i < p0.length; i += 4) {
      if (p0[i] < 250 || p0[i + 1] < 250 || p0[i + 2] < 250) ink++;
    }
    out.ink_fraction = ink / (p0.length / 4);
    slider.value = String(NF - 1);
    slider.dispatchEvent(new Event("input"));
    const p1 = pixels();
    let changed = 0;
    for (let i = 0; i < p0.length; i += 4) {
      if (p0[i] !== p1[i] || p0[i + 1] !== p1[i + 1] || p0[i + 2] !== p1[i + 2]) changed++;
    }
    out.changed_fraction = changed / (p0.length / 4);
    out.frame_after_slider = frame;
    // Time a frame: draw and read one pixel back (which waits for the
    // drawing to be rasterised).
    const times = [];
    const mid = Math.floor(NF / 2);
    for (let k = 0; k < 15; k++) {
      const t0 = performance.now();
      frame = (mid + k) % NF;
      draw();
      sctx.getImageData(0, 0, 1, 1);
      times.push(performance.now() - t0);
    }
    times.sort((a, b) => a - b);
    out.draw_ms_median = times[Math.floor(times.length / 2)];
    out.draw_ms_max = times[times.length - 1];
    out.canvas = [W, H];
    out.errors = window.shoalErrors.slice();
    const pre = document.getElementById("selftest");
    pre.textContent = JSON.stringify(out);
    pre.hidden = false;
  }
})();
