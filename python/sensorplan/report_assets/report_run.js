// The run report (sensorplan.report): the front, the cell in 3-D, the arm's motion, the convergence.
// Everything is computed in Python; this script only lays the numbers out as plotly traces. The
// page's state is window.sensorplan (the selected plan and frame), for the browser tests.
(function () {
  "use strict";
  const D = window.SENSORPLAN;
  const plans = D.plans;
  const n = plans.length ? plans[0].order.length : 0;
  const steps = D.steps;
  const frames = n * steps + 1;
  const nLinks = D.link_names.length;
  const config = { responsive: true, displaylogo: false };
  const state = { plan: -1, frame: 0, timer: null, frames: frames };
  window.sensorplan = state;

  function decode(q) {
    const bytes = atob(q.data);
    const ints = new Int16Array(bytes.length / 2);
    for (let i = 0; i < ints.length; i++) {
      const v = bytes.charCodeAt(2 * i) | (bytes.charCodeAt(2 * i + 1) << 8);
      ints[i] = v > 32767 ? v - 65536 : v;
    }
    const out = new Float64Array(ints.length);
    for (let i = 0; i < ints.length; i++) out[i] = ints[i] * q.scale;
    return out;
  }
  const motion = D.motion_frames ? decode(D.motion_frames) : null;

  // The world pose of link `link` at frame `frame` of plan `plan`, as a 4x4 row-major array.
  function linkFrame(plan, frame, link) {
    const o = ((plan * frames + frame) * nLinks + link) * 12;
    const m = motion;
    return [
      [m[o], m[o + 1], m[o + 2], m[o + 9]],
      [m[o + 3], m[o + 4], m[o + 5], m[o + 10]],
      [m[o + 6], m[o + 7], m[o + 8], m[o + 11]],
      [0, 0, 0, 1],
    ];
  }
  state.linkFrame = function (frame, link) {
    return linkFrame(state.plan, frame, link);
  };

  function fmt1(v) {
    return v.toExponential(3);
  }
  function fmt2(v) {
    return Number(v.toPrecision(4)).toString();
  }

  // -- the arm -----------------------------------------------------------------------------------
  const arm = D.arm;
  const meshArm = arm.vertices !== undefined;
  function armPoints(plan, frame) {
    const x = [], y = [], z = [];
    if (!motion) return { x: x, y: y, z: z };
    if (meshArm) {
      const V = arm.vertices, L = arm.link;
      for (let v = 0; v < L.length; v++) {
        const o = ((plan * frames + frame) * nLinks + L[v]) * 12;
        const p = V[v];
        x.push(motion[o] * p[0] + motion[o + 1] * p[1] + motion[o + 2] * p[2] + motion[o + 9]);
        y.push(motion[o + 3] * p[0] + motion[o + 4] * p[1] + motion[o + 5] * p[2] + motion[o + 10]);
        z.push(motion[o + 6] * p[0] + motion[o + 7] * p[1] + motion[o + 8] * p[2] + motion[o + 11]);
      }
    } else {
      for (let l = 0; l < nLinks; l++) {
        const o = ((plan * frames + frame) * nLinks + l) * 12;
        x.push(motion[o + 9]);
        y.push(motion[o + 10]);
        z.push(motion[o + 11]);
      }
    }
    return { x: x, y: y, z: z };
  }
  function armTrace(plan, frameList, style) {
    const x = [], y = [], z = [], i = [], j = [], k = [];
    for (const f of frameList) {
      const p = armPoints(plan, f);
      const base = x.length;
      x.push(...p.x);
      y.push(...p.y);
      z.push(...p.z);
      if (meshArm) {
        for (let t = 0; t < arm.faces[0].length; t++) {
          i.push(arm.faces[0][t] + base);
          j.push(arm.faces[1][t] + base);
          k.push(arm.faces[2][t] + base);
        }
      } else {
        x.push(null);
        y.push(null);
        z.push(null);
      }
    }
    if (meshArm) {
      return Object.assign(
        { type: "mesh3d", x: x, y: y, z: z, i: i, j: j, k: k, flatshading: true, hoverinfo: "skip" },
        style.mesh
      );
    }
    return Object.assign({ type: "scatter3d", mode: "lines+markers", x: x, y: y, z: z, hoverinfo: "skip" }, style.line);
  }

  // -- the cell ----------------------------------------------------------------------------------
  const scene = D.scene;
  function staticTraces() {
    const M = scene.mesh;
    const traces = [
      {
        type: "mesh3d", name: "object", x: M.vertices[0], y: M.vertices[1], z: M.vertices[2],
        i: M.faces[0], j: M.faces[1], k: M.faces[2], color: "#b9bec8", flatshading: true,
        lighting: { ambient: 0.45, diffuse: 0.8, specular: 0.15, roughness: 0.7 },
        lightposition: { x: -100, y: -200, z: 300 }, hoverinfo: "skip",
      },
    ];
    const B = scene.boxes;
    traces.push(
      B
        ? {
            type: "mesh3d", name: "table and obstacles", x: B.vertices[0], y: B.vertices[1], z: B.vertices[2],
            i: B.faces[0], j: B.faces[1], k: B.faces[2], facecolor: B.obstacle.map((o) => (o ? "#8c564b" : "#d8c3a0")),
            opacity: 0.45, flatshading: true, hoverinfo: "skip",
          }
        : { type: "scatter3d", mode: "markers", x: [], y: [], z: [], name: "no table", hoverinfo: "skip" }
    );
    traces.push({
      type: "scatter3d", mode: "lines", name: "viewing sphere", x: scene.sphere[0], y: scene.sphere[1],
      z: scene.sphere[2], line: { color: "rgba(70,80,100,0.35)", width: 1.5 }, hoverinfo: "skip",
    });
    const X = scene.dropped;
    if (X && X[0].length) {
      traces.push({
        type: "scatter3d", mode: "markers", name: `unseeable, left out (${X[0].length})`, x: X[0], y: X[1], z: X[2],
        marker: { size: 3, symbol: "x", color: "#d62728" }, hoverinfo: "skip",
      });
    }
    return traces;
  }
  const fixed = staticTraces();
  const [umin, umax] = D.uncertainty_range;

  function planTraces(p) {
    const P = plans[p];
    const F = scene.features;
    const u = D.uncertainty[p];
    const colour = u.map((v) => (v === null ? umax : v));
    const hover = u.map(
      (v, f) => `feature ${f}: ` + (v === null ? "not reconstructed" : `log10 largest variance ${v.toFixed(2)}`) +
        `<br>seen by ${P.views[f]} camera${P.views[f] === 1 ? "" : "s"}`
    );
    const features = {
      type: "scatter3d", mode: "markers", name: "features", x: F[0], y: F[1], z: F[2], hovertext: hover,
      hovertemplate: "%{hovertext}<extra></extra>",
      marker: {
        size: 4, color: colour, cmin: umin, cmax: umax, colorscale: "Viridis", reversescale: true,
        line: { width: 0 },
        colorbar: {
          title: { text: "log10 largest<br>covariance<br>diagonal [m²]", side: "top" }, thickness: 14, len: 0.55,
          x: 0.98, y: 0.5,
        },
      },
    };
    const sx = [], sy = [], sz = [], fx = [], fy = [], fz = [], cx = [], cy = [], cz = [], ct = [], ch = [];
    const nx = [], ny = [], nz = [];
    P.frustums.forEach((fr, s) => {
      const c = fr[0];
      for (const f of P.sees[s]) {
        sx.push(c[0], F[0][f], null);
        sy.push(c[1], F[1][f], null);
        sz.push(c[2], F[2][f], null);
      }
      for (let e = 1; e <= 4; e++) {
        fx.push(c[0], fr[e][0], null);
        fy.push(c[1], fr[e][1], null);
        fz.push(c[2], fr[e][2], null);
      }
      for (const e of [1, 2, 3, 4, 1]) {
        fx.push(fr[e][0]);
        fy.push(fr[e][1]);
        fz.push(fr[e][2]);
      }
      fx.push(null);
      fy.push(null);
      fz.push(null);
      cx.push(c[0]);
      cy.push(c[1]);
      cz.push(c[2]);
      // the number a little beyond the frustum's far face, clear of the camera body on the arm
      const far = [0, 1, 2].map((a) => (fr[1][a] + fr[2][a] + fr[3][a] + fr[4][a]) / 4);
      nx.push(c[0] + 1.25 * (far[0] - c[0]));
      ny.push(c[1] + 1.25 * (far[1] - c[1]));
      nz.push(c[2] + 1.25 * (far[2] - c[2]));
      ct.push(String(s + 1));
      ch.push(`camera ${s + 1} of ${n}: sees ${P.sees[s].length} features` + (P.repaired[s] ? " (repaired)" : ""));
    });
    const colour3 = P.colour;
    const sight = {
      type: "scatter3d", mode: "lines", name: "lines of sight", x: sx, y: sy, z: sz,
      line: { color: colour3, width: 1 }, opacity: 0.35, hoverinfo: "skip",
    };
    const frustums = {
      type: "scatter3d", mode: "lines", name: "camera frustums", x: fx, y: fy, z: fz,
      line: { color: colour3, width: 5 }, hoverinfo: "skip",
    };
    const cameras = {
      type: "scatter3d", mode: "markers", name: "cameras", x: cx, y: cy, z: cz, hovertext: ch,
      hovertemplate: "%{hovertext}<extra></extra>", marker: { size: 4, color: colour3 },
    };
    const numbers = {
      type: "scatter3d", mode: "text", name: "visiting order", x: nx, y: ny, z: nz, text: ct, hovertext: ch,
      hovertemplate: "%{hovertext}<extra></extra>", showlegend: false,
      textfont: { size: 18, color: colour3, family: "system-ui, sans-serif" },
    };
    const views = [];
    for (let s = 1; s <= n; s++) views.push(s * steps);
    const ghosts = armTrace(p, views, {
      mesh: { name: "arm at each view", color: "#8a94a6", opacity: 0.16 },
      line: { name: "arm at each view", line: { color: "rgba(90,100,120,0.35)", width: 4 }, marker: { size: 2 } },
    });
    const moving = armTrace(p, [state.frame], {
      mesh: {
        name: "arm", color: "#5b6b82", opacity: 1,
        lighting: { ambient: 0.45, diffuse: 0.8, specular: 0.3, roughness: 0.5 },
      },
      line: { name: "arm", line: { color: "#2d3440", width: 8 }, marker: { size: 3, color: "#2d3440" } },
    });
    return [features, sight, frustums, cameras, numbers, ghosts, moving];
  }
  const ARM = fixed.length + 6;
  const eye = (function () {
    const az = (-125 * Math.PI) / 180, el = (24 * Math.PI) / 180, r = 1.45;
    return { x: r * Math.cos(el) * Math.cos(az), y: r * Math.cos(el) * Math.sin(az), z: r * Math.sin(el) };
  })();
  const axis = (t) => ({
    title: { text: t }, backgroundcolor: "#f7f8fa", gridcolor: "#e4e7ec", zerolinecolor: "#d0d5dd",
    showbackground: true, tickfont: { size: 10 },
  });
  const cellLayout = {
    margin: { l: 0, r: 0, t: 0, b: 0 }, showlegend: true, uirevision: "cell",
    legend: { x: 0.01, y: 0.99, bgcolor: "rgba(255,255,255,0.75)", font: { size: 11 } },
    scene: {
      aspectmode: "data", camera: { eye: eye, up: { x: 0, y: 0, z: 1 } },
      xaxis: axis("x [m]"), yaxis: axis("y [m]"), zaxis: axis("z [m]"),
    },
    paper_bgcolor: "#ffffff",
  };

  // -- the front ---------------------------------------------------------------------------------
  const frontDiv = document.getElementById("front");
  const all = plans.map((_, i) => i);
  const coverText = (i) => (D.coverage ? `<br>coverage = ${(100 * plans[i].coverage).toFixed(1)} %` : "");
  const hoverOf = (i) =>
    `<b>plan ${i}${plans[i].label ? " (" + plans[i].label + ")" : ""}</b><br>f1 = ${fmt1(plans[i].f1)} m²` +
    `<br>f2 = ${fmt2(plans[i].f2)} ${D.unit}${coverText(i)}` +
    `<br>cameras (azimuth, elevation) in visiting order:<br>${plans[i].cameras}`;
  // With coverage (a third objective, or a minimum below 1): plans coloured by it, and no line joining them.
  const frontMarker = D.coverage
    ? {
        size: 8, color: all.map((i) => 100 * plans[i].coverage), colorscale: "Viridis", cmax: 100,
        colorbar: { title: { text: `coverage [%]<br>(>= ${D.min_views} views)`, side: "top" }, thickness: 12 },
      }
    : { color: "#59606b", size: 7 };
  const frontTraces = [
    {
      type: "scatter", mode: D.coverage ? "markers" : "lines+markers", name: `front (${plans.length} plans)`,
      x: all.map((i) => plans[i].f1), y: all.map((i) => plans[i].f2), customdata: all,
      hovertext: all.map(hoverOf), hovertemplate: "%{hovertext}<extra></extra>",
      line: { color: "#c5cad3", width: 1 }, marker: frontMarker,
    },
    {
      type: "scatter", mode: "markers+text", name: "chosen plans A-F",
      x: D.chosen.map((i) => plans[i].f1), y: D.chosen.map((i) => plans[i].f2), customdata: D.chosen,
      text: D.chosen.map((i) => plans[i].label), textposition: "top right",
      textfont: { size: 15, color: D.chosen.map((i) => plans[i].colour), family: "system-ui, sans-serif" },
      hovertext: D.chosen.map(hoverOf), hovertemplate: "%{hovertext}<extra></extra>",
      marker: { size: 13, color: D.chosen.map((i) => plans[i].colour), line: { color: "#111", width: 1 } },
    },
    {
      type: "scatter", mode: "markers", name: "shown in the cell", x: [], y: [], hoverinfo: "skip",
      marker: { size: 24, symbol: "circle-open", color: "#111", line: { width: 2 } },
    },
  ];
  const frontLayout = {
    margin: { l: 64, r: 12, t: 8, b: 52 }, hovermode: "closest", clickmode: "event",
    xaxis: { type: "log", title: { text: `f1: ${D.accuracy} [m²] (log scale)` }, exponentformat: "power",
             gridcolor: "#eceef2" },
    yaxis: { title: { text: `f2: ${D.motion} [${D.unit}]` }, gridcolor: "#eceef2" },
    legend: { x: 0.99, xanchor: "right", y: 0.99, bgcolor: "rgba(255,255,255,0.8)" },
    plot_bgcolor: "#ffffff",
  };

  // -- selecting a plan, moving the arm ----------------------------------------------------------
  const cellDiv = document.getElementById("cell");
  const slider = document.getElementById("slider");
  const stepText = document.getElementById("step");
  slider.max = String(frames - 1);

  function stepLabel(f) {
    if (f === 0) return "home";
    if (f % steps === 0) return `at view ${f / steps} of ${n}`;
    return `moving to view ${Math.ceil(f / steps)} of ${n}`;
  }
  function setFrame(f) {
    state.frame = f;
    slider.value = String(f);
    stepText.textContent = stepLabel(f);
    if (state.plan < 0 || !motion) return;
    const p = armPoints(state.plan, f);
    Plotly.restyle(cellDiv, { x: [p.x], y: [p.y], z: [p.z] }, [ARM]);
  }
  function select(i) {
    if (i === state.plan || i < 0 || i >= plans.length) return;
    state.plan = i;
    const P = plans[i];
    Plotly.react(cellDiv, fixed.concat(planTraces(i)), cellLayout, config);
    Plotly.restyle(frontDiv, { x: [[P.f1]], y: [[P.f2]] }, [2]);
    document.getElementById("plan-title").innerHTML =
      `<span style="color:${P.colour}">plan ${i}${P.label ? " (" + P.label + ")" : ""}</span>: ` +
      `f1 ${fmt1(P.f1)} m², f2 ${fmt2(P.f2)} ${D.unit}` +
      (D.coverage ? `, ${(100 * P.coverage).toFixed(1)} % of the features covered` : "");
    document.getElementById("plan-info").textContent =
      `Cameras (azimuth, elevation) [deg] in visiting order: ${P.cameras}. The arm is drawn from ${arm.source} ` +
      "posed by FK: faint at each view, solid along the motion (home, then each view in joint space).";
    for (const row of document.querySelectorAll("#plans tr[data-plan]")) {
      row.classList.toggle("selected", Number(row.dataset.plan) === i);
    }
    setFrame(state.frame);
  }
  state.select = select;

  function play() {
    const button = document.getElementById("play");
    if (state.timer) {
      clearInterval(state.timer);
      state.timer = null;
      button.innerHTML = "&#9654; play";
      return;
    }
    if (state.frame >= frames - 1) setFrame(0);
    button.innerHTML = "&#10074;&#10074; pause";
    state.timer = setInterval(function () {
      if (state.frame >= frames - 1) {
        play();
        return;
      }
      setFrame(state.frame + 1);
    }, 90);
  }

  // -- tables ------------------------------------------------------------------------------------
  function planTable() {
    const t = document.getElementById("plans");
    const coverHead = D.coverage ? "<th>coverage [%]</th>" : "";
    const rows = [
      `<tr><th>plan</th><th>f1 [m²]</th><th>f2 [${D.unit}]</th>${coverHead}<th>cameras in visiting order [deg]</th></tr>`,
    ];
    for (const i of D.chosen) {
      const P = plans[i];
      rows.push(
        `<tr data-plan="${i}"><td><span class="swatch" style="background:${P.colour}">${P.label}</span></td>` +
          `<td class="num">${fmt1(P.f1)}</td><td class="num">${fmt2(P.f2)}</td>` +
          (D.coverage ? `<td class="num">${(100 * P.coverage).toFixed(1)}</td>` : "") +
          `<td class="cams">${P.cameras}</td></tr>`
      );
    }
    t.innerHTML = rows.join("");
    for (const row of t.querySelectorAll("tr[data-plan]")) {
      row.addEventListener("click", () => select(Number(row.dataset.plan)));
    }
  }
  function esc(s) {
    return String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);
  }
  function cell(v) {
    if (typeof v === "number") return Number.isInteger(v) ? v.toLocaleString("en") : Number(v.toPrecision(6)).toString();
    if (v !== null && typeof v === "object") return esc(JSON.stringify(v).replace(/,/g, ", "));
    return esc(v === "" ? "(none)" : v);
  }
  function table(caption, obj) {
    const rows = Object.entries(obj).map(([k, v]) => `<tr><td>${esc(k)}</td><td>${cell(v)}</td></tr>`);
    return `<table><caption>${esc(caption)}</caption>${rows.join("")}</table>`;
  }
  function summary() {
    const parts = [];
    const run = Object.assign({ "sensorplan version": D.version, seed: D.seed, "front size": plans.length }, D.statistics);
    if (D.timings) {
      if (D.timings.seconds !== undefined && D.timings.seconds !== null) run["planning time [s]"] = D.timings.seconds;
      if (D.timings.threads !== undefined) run.threads = D.timings.threads === 0 ? "all cores" : D.timings.threads;
    }
    run["arm drawn from"] = arm.source;
    parts.push(table("run", run));
    for (const [section, values] of Object.entries(D.scenario)) {
      if (values !== null && typeof values === "object" && !Array.isArray(values)) parts.push(table(section, values));
    }
    document.getElementById("summary").innerHTML = parts.join("");
    const s = D.statistics;
    document.getElementById("subtitle").textContent =
      `${plans.length} plans on the front after ${s.generations} generations and ${(s.evaluations || 0).toLocaleString("en")} ` +
      `evaluations · ${n} cameras · robot ${D.scenario.robot.urdf || D.scenario.robot.model} · sensorplan ${D.version}`;
    document.getElementById("footer").textContent =
      "A self-contained page written by sensorplan: plotly's JavaScript and every number are in this file; " +
      "it opens offline and makes no request.";
  }

  // -- convergence -------------------------------------------------------------------------------
  function convergence() {
    const g = D.history.map((h) => h.generation);
    Plotly.newPlot(
      "convergence",
      [
        { type: "scatter", mode: "lines", name: "hypervolume", x: g, y: D.history.map((h) => h.hypervolume),
          line: { color: "#1f77b4", width: 2.5 } },
        { type: "scatter", mode: "lines", name: "feasible fraction", x: g, yaxis: "y2",
          y: D.history.map((h) => h.feasible_fraction), line: { color: "#2ca02c", width: 2, dash: "dash" } },
      ],
      {
        margin: { l: 60, r: 60, t: 8, b: 44 }, hovermode: "x unified",
        xaxis: { title: { text: "generation" }, gridcolor: "#eceef2" },
        yaxis: { title: { text: "hypervolume (normalised)" }, color: "#1f77b4", gridcolor: "#eceef2" },
        yaxis2: { title: { text: "feasible fraction" }, overlaying: "y", side: "right", range: [-0.02, 1.02],
                  color: "#2ca02c", showgrid: false },
        legend: { x: 0.99, xanchor: "right", y: 0.05, bgcolor: "rgba(255,255,255,0.8)" },
      },
      config
    );
  }

  // -- start -------------------------------------------------------------------------------------
  planTable();
  summary();
  convergence();
  Plotly.newPlot(frontDiv, frontTraces, frontLayout, config);
  frontDiv.on("plotly_click", (ev) => {
    if (ev.points.length && ev.points[0].customdata !== undefined) select(Number(ev.points[0].customdata));
  });
  Plotly.newPlot(cellDiv, fixed, cellLayout, config);
  slider.addEventListener("input", () => setFrame(Number(slider.value)));
  document.getElementById("play").addEventListener("click", play);
  if (plans.length) select(D.chosen.length ? D.chosen[Math.min(2, D.chosen.length - 1)] : 0);
  else document.getElementById("plan-title").textContent = "no feasible plan";
  state.ready = true;
})();
