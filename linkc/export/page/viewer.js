/* linkc viewer page: poses a linkage and draws it with three.js (vendored as LinkcThree).
 *
 * The page's data (script#linkc-data, written by linkc/export/html_data.py) is in model
 * units (radians, model lengths) and the Ground frame; matrices are row-major arrays of 16.
 * window.linkc = {ready, set(values), setParameters(values), pose()} is the page API.
 */
(function () {
  "use strict";
  const THREE = window.LinkcThree;
  const data = JSON.parse(document.getElementById("linkc-data").textContent);
  const loopFunctions = window.LINKC_LOOPS || [];
  const serverMode = data.solver === "server";
  const $ = (id) => document.getElementById(id);

  // ------------------------------------------------------------------ 4x4 matrices
  const I4 = () => [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  function mul(a, b) {
    const o = new Array(16);
    for (let i = 0; i < 4; i++) {
      for (let j = 0; j < 4; j++) {
        o[4 * i + j] = a[4 * i] * b[j] + a[4 * i + 1] * b[4 + j] + a[4 * i + 2] * b[8 + j] +
          a[4 * i + 3] * b[12 + j];
      }
    }
    return o;
  }
  function rigidInverse(a) {
    const o = I4();
    for (let i = 0; i < 3; i++) {
      for (let j = 0; j < 3; j++) o[4 * i + j] = a[4 * j + i];
    }
    for (let i = 0; i < 3; i++) {
      o[4 * i + 3] = -(o[4 * i] * a[3] + o[4 * i + 1] * a[7] + o[4 * i + 2] * a[11]);
    }
    return o;
  }
  function elementary(rotation, axis, v) {
    const m = I4();
    if (!rotation) {
      m[4 * axis + 3] = v;
      return m;
    }
    const c = Math.cos(v), s = Math.sin(v);
    const [i, j] = [[1, 2], [2, 0], [0, 1]][axis];
    m[4 * i + i] = c; m[4 * i + j] = -s; m[4 * j + i] = s; m[4 * j + j] = c;
    return m;
  }

  // ------------------------------------------------------------------ kinematics
  let chain = data.chain;
  let constants = data.constants;
  function forward(x) {
    const t = new Array(chain.nLinks);
    t[0] = I4();
    for (const step of chain.steps) {
      let cur = t[step.parent];
      for (const f of step.factors) {
        if (f.m !== undefined) {
          cur = mul(cur, chain.mats[f.m]);
        } else {
          let v = x[f.c];
          if (f.o >= 0) v += chain.scalars[f.o];
          cur = mul(cur, elementary(f.r !== undefined, f.r !== undefined ? f.r : f.t, f.k * v));
        }
      }
      t[step.child] = cur;
    }
    return t;
  }
  function residual(x) {
    const t = forward(x);
    const out = [];
    for (const lp of data.loops) {
      const a = mul(t[lp.lower], chain.mats[lp.lowerMarker]);
      const b = mul(t[lp.upper], chain.mats[lp.upperMarker]);
      const e = mul(rigidInverse(a), b);
      for (const [i, j, scale, target] of lp.rows) out.push((e[4 * i + j] - target) * scale);
    }
    return out;
  }
  const maxAbs = (v) => v.reduce((m, a) => Math.max(m, Math.abs(a)), 0);

  function solveLinear(a, b) {
    // Gaussian elimination with partial pivoting (a: n x n rows, b: n); null if singular
    const n = b.length;
    const m = a.map((row, i) => row.concat([b[i]]));
    for (let c = 0; c < n; c++) {
      let p = c;
      for (let r = c + 1; r < n; r++) if (Math.abs(m[r][c]) > Math.abs(m[p][c])) p = r;
      if (!(Math.abs(m[p][c]) > 1e-300)) return null;
      [m[c], m[p]] = [m[p], m[c]];
      for (let r = c + 1; r < n; r++) {
        const f = m[r][c] / m[c][c];
        if (f !== 0) for (let k = c; k <= n; k++) m[r][k] -= f * m[c][k];
      }
    }
    const out = new Array(n);
    for (let r = n - 1; r >= 0; r--) {
      let s = m[r][n];
      for (let k = r + 1; k < n; k++) s -= m[r][k] * out[k];
      out[r] = s / m[r][r];
    }
    return out;
  }
  function jacobian(x, columns) {
    // central differences of the residual in the given coordinates: rows x columns
    const cols = columns.map((c) => {
      const h = 1e-6 * data.colScale[c];
      const xp = x.slice(), xm = x.slice();
      xp[c] += h; xm[c] -= h;
      const fp = residual(xp), fm = residual(xm);
      return fp.map((v, r) => (v - fm[r]) / (2 * h));
    });
    const rows = cols.length ? cols[0].length : 0;
    return Array.from({ length: rows }, (_, r) => cols.map((col) => col[r]));
  }
  function leastSquaresStep(j, f) {
    if (j.length === f.length && j.length === (j[0] || []).length) {
      return solveLinear(j, f.map((v) => -v));
    }
    const n = (j[0] || []).length;
    const jtj = Array.from({ length: n }, (_, a) => Array.from({ length: n }, (_, b) =>
      j.reduce((s, row) => s + row[a] * row[b], 0) + (a === b ? 1e-12 : 0)));
    const jtf = Array.from({ length: n }, (_, a) => -j.reduce((s, row, r) => s + row[a] * f[r], 0));
    return solveLinear(jtj, jtf);
  }
  function newton(x0) {
    // Newton on the unknown coordinates; {x, converged}
    const u = data.unknownIndex;
    let x = x0.slice();
    let f = residual(x);
    for (let it = 0; it < 40; it++) {
      if (maxAbs(f) < 1e-13) return { x, converged: true };
      const dx = leastSquaresStep(jacobian(x, u), f);
      if (!dx || dx.some((v) => !isFinite(v))) return { x, converged: false };
      let worst = 0;
      dx.forEach((v, k) => { worst = Math.max(worst, Math.abs(v) / data.colScale[u[k]]); });
      const damp = worst > 0.5 ? 0.5 / worst : 1;
      let trial = x.slice();
      u.forEach((c, k) => { trial[c] += damp * dx[k]; });
      let ft = residual(trial);
      if (!(maxAbs(ft) < maxAbs(f)) && it > 2 && maxAbs(f) < 1e-11) return { x, converged: true };
      x = trial; f = ft;
    }
    return { x, converged: maxAbs(f) < 1e-11 };
  }
  function tangentPredict(x, target) {
    // first-order predictor: unknowns follow the drivers along the solution curve
    const d = data.driverIndex, u = data.unknownIndex;
    const out = x.slice();
    d.forEach((c, k) => { out[c] = target[k]; });
    if (!u.length || !d.length) return out;
    const ju = jacobian(x, u), jd = jacobian(x, d);
    const rhs = ju.map((row, r) => -d.reduce((s, c, k) => s + jd[r][k] * (target[k] - x[c]), 0));
    const du = leastSquaresStep(ju, rhs.map((v) => -v));
    if (du && du.every((v) => isFinite(v))) u.forEach((c, k) => { out[c] += du[k]; });
    return out;
  }
  function scaledJump(a, b, columns) {
    return columns.reduce((m, c) => Math.max(m, Math.abs(a[c] - b[c]) / data.colScale[c]), 0);
  }
  function numericSolve(from, target, depth) {
    // continuation from `from` (solved) to the driver values `target`, halving steps
    const pred = tangentPredict(from, target);
    const res = newton(pred);
    if (res.converged && scaledJump(res.x, pred, data.unknownIndex) < 0.2) return res.x;
    if (depth >= 14) return null;
    const mid = data.driverIndex.map((c, k) => 0.5 * (from[c] + target[k]));
    const half = numericSolve(from, mid, depth + 1);
    return half ? numericSolve(half, target, depth + 1) : null;
  }
  function tableSolve(target) {
    // interpolation of the solved motion (nearest interval in the scaled driver distance)
    const tab = data.table;
    if (!tab) return null;
    const d = data.driverIndex;
    const dist = (row) => d.reduce((s, c, k) => s + ((row[k] - target[k]) / data.colScale[c]) ** 2, 0);
    let best = null;
    for (let f = 0; f + 1 < tab.drivers.length; f++) {
      const a = tab.drivers[f], b = tab.drivers[f + 1];
      let num = 0, den = 0;
      d.forEach((c, k) => { num += (target[k] - a[k]) * (b[k] - a[k]); den += (b[k] - a[k]) ** 2; });
      const s = den > 0 ? Math.min(1, Math.max(0, num / den)) : 0;
      const row = a.map((v, k) => v + s * (b[k] - v));
      const e = dist(row);
      if (!best || e < best.e - 1e-15) best = { e, f, s };
    }
    if (!best || best.e > 1e-12) return null;
    const xa = tab.x[best.f], xb = tab.x[best.f + 1];
    const x = xa.map((v, k) => v + best.s * (xb[k] - v));
    d.forEach((c, k) => { x[c] = target[k]; });
    return x;
  }
  function closedFormSolve(from, target) {
    const x = from.slice();
    data.driverIndex.forEach((c, k) => { x[c] = target[k]; });
    const env = Object.assign({}, constants);
    data.coordinates.forEach((n, k) => { env[n] = x[k]; });
    for (let l = 0; l < data.closedForm.length; l++) {
      const loop = data.closedForm[l];
      const values = loopFunctions[l](env)[loop.branch];
      if (values.some((v) => !isFinite(v))) return null;
      loop.unknowns.forEach((c, k) => { x[c] = values[k]; env[data.coordinates[c]] = values[k]; });
    }
    return x;
  }
  function solveLocal(from, target) {
    if (data.solver === "tree") {
      const x = from.slice();
      data.driverIndex.forEach((c, k) => { x[c] = target[k]; });
      return x;
    }
    if (data.solver === "closed-form") return closedFormSolve(from, target);
    if (data.solver === "table") return tableSolve(target);
    return numericSolve(from, target, 0);
  }

  // ------------------------------------------------------------------ page state
  const state = {
    x: data.x0.slice(),
    parameters: Object.fromEntries(data.parameters.map((p) => [p.name, p.value])),
    links: null, // array of 16-arrays (Ground frame, model units)
    playing: false,
    time: 0,
  };
  state.links = forward(state.x);
  const drivers = () => data.driverIndex.map((c) => state.x[c]);

  function showMessage(text) {
    const box = $("linkc-message");
    box.textContent = text || "";
    box.hidden = !text;
  }
  const fmtAngle = (v) => (v * 180 / Math.PI).toFixed(2) + "\u00b0";
  const fmtLength = (v) => Number(v.toPrecision(6)) + " " + data.unit;
  function updateReadout() {
    data.drivers.forEach((d, k) => {
      const v = state.x[data.driverIndex[k]];
      const input = document.querySelector(`input[data-variable="${CSS.escape(d.name)}"]`);
      if (input && document.activeElement !== input) input.value = String(toSlider(d, v));
      const out = $("value-" + k);
      if (out) out.textContent = d.kind === "R" ? fmtAngle(v) : fmtLength(v);
    });
    data.parameters.forEach((p, k) => {
      const out = $("param-value-" + k);
      if (out) out.textContent = Number(state.parameters[p.name].toPrecision(6)).toString();
    });
  }
  const toSlider = (d, v) => (d.kind === "R" ? v * 180 / Math.PI : v);
  const fromSlider = (d, v) => (d.kind === "R" ? v * Math.PI / 180 : v);

  // ------------------------------------------------------------------ server
  async function ask(path, body) {
    const response = await fetch(path, {
      method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
    });
    return response.json();
  }
  function adoptServerPose(answer) {
    state.x = answer.x;
    if (answer.parameters) state.parameters = answer.parameters;
    if (answer.chain) chain = answer.chain;
    if (answer.constants) constants = answer.constants;
    if (answer.table !== undefined) data.table = answer.table;
    if (answer.markers) data.markers = answer.markers;
    state.links = answer.links.map((m) => m.flat());
  }

  // ------------------------------------------------------------------ API
  let queue = Promise.resolve();
  const enqueue = (job) => (queue = queue.then(job, job));
  function apply(values) {
    const target = drivers();
    for (const [name, v] of Object.entries(values)) {
      const k = data.drivers.findIndex((d) => d.name === name);
      if (k < 0) throw new Error(`${name} is not a driving variable of ${data.name} (driving ` +
        `variables: ${data.drivers.map((d) => d.name).join(", ") || "none"})`);
      if (typeof v !== "number" || !isFinite(v)) throw new Error(`${name}: not a finite number`);
      target[k] = v;
    }
    return target;
  }
  function describe(target) {
    return data.drivers.map((d, k) => `${d.name} = ` +
      (d.kind === "R" ? fmtAngle(target[k]) : fmtLength(target[k]))).join(", ");
  }
  async function setDrivers(values) {
    const target = apply(values);
    let x = null, message = null;
    if (serverMode) {
      const answer = await ask("api/pose", {
        values: Object.fromEntries(data.drivers.map((d, k) => [d.name, target[k]])),
        parameters: state.parameters, from: state.x,
      });
      if (answer.ok) { adoptServerPose(answer); x = state.x; } else message = answer.message;
    } else {
      x = solveLocal(state.x, target);
      if (x) { state.x = x; state.links = forward(x); }
    }
    if (!x) {
      message = message || (data.solver === "table"
        ? `${describe(target)} is outside the solved motion this page holds (linkc serve ` +
          "solves any value; the last pose is kept)"
        : `${data.name} cannot close at ${describe(target)}: out of reach ` +
          "(the last pose that closed is kept)");
      showMessage(message);
      updateReadout();
      return { ok: false, message };
    }
    showMessage("");
    drawPose();
    return { ok: true };
  }
  async function setParameters(values) {
    if (!serverMode) {
      const message = "parameters change only under `linkc serve` (this page is static)";
      showMessage(message);
      return { ok: false, message };
    }
    const parameters = Object.assign({}, state.parameters);
    for (const [name, v] of Object.entries(values)) {
      if (!(name in parameters)) throw new Error(`${name} is not a simple parameter of ${data.name}`);
      parameters[name] = v;
    }
    const answer = await ask("api/pose", {
      values: Object.fromEntries(data.drivers.map((d, k) => [d.name, state.x[data.driverIndex[k]]])),
      parameters, from: state.x, fromParameters: state.parameters, scene: true,
    });
    if (!answer.ok) {
      showMessage(answer.message);
      updateReadout();
      return { ok: false, message: answer.message };
    }
    adoptServerPose(answer);
    if (answer.gltf) await loadModel(answer.gltf);
    showMessage("");
    drawPose();
    return { ok: true };
  }
  function pose() {
    const links = {};
    data.links.forEach((name, i) => {
      const m = state.links[i];
      links[name] = [m.slice(0, 4), m.slice(4, 8), m.slice(8, 12), m.slice(12, 16)];
    });
    const coordinates = Object.fromEntries(data.coordinates.map((n, k) => [n, state.x[k]]));
    return { links, coordinates, parameters: Object.assign({}, state.parameters) };
  }

  // ------------------------------------------------------------------ drawing
  const mpu = data.metresPerUnit;
  const canvas = $("linkc-canvas");
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf3f4f6);
  const camera = new THREE.PerspectiveCamera(40, 1, 1e-4, 1e4);
  const controls = new THREE.OrbitControls(camera, canvas);
  controls.enableDamping = false;
  // frames are drawn only when something changed (an idle page costs no CPU)
  let needsDraw = true;
  function redraw() { needsDraw = true; }
  controls.addEventListener("change", redraw);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x5b606b, 0.9));
  const headlight = new THREE.DirectionalLight(0xffffff, 1.5);
  camera.add(headlight);
  headlight.position.set(0.3, 0.5, 1);
  scene.add(camera);
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  scene.add(sun);
  let root = null; // the glTF's scene
  let ground = null; // its root node: the z-up Ground frame, in metres
  const linkNodes = new Map(); // link index -> three object
  const markerObjects = [];
  const traceObjects = [];

  function toThree(m) {
    const t = new THREE.Matrix4();
    t.set(m[0], m[1], m[2], m[3] * mpu, m[4], m[5], m[6], m[7] * mpu,
      m[8], m[9], m[10], m[11] * mpu, 0, 0, 0, 1);
    return t;
  }
  function drawPose() {
    for (const [i, node] of linkNodes) {
      node.matrix.copy(toThree(state.links[i]));
      node.matrixWorldNeedsUpdate = true;
    }
    updateReadout();
    redraw();
  }
  function axesObject(frame, size) {
    const p = [frame[3], frame[7], frame[11]].map((v) => v * mpu);
    const pos = [], col = [];
    const colors = [[1, 0, 0], [0, 0.7, 0], [0, 0, 1]];
    for (let a = 0; a < 3; a++) {
      pos.push(...p, p[0] + frame[a] * size, p[1] + frame[4 + a] * size, p[2] + frame[8 + a] * size);
      col.push(...colors[a], ...colors[a]);
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.Float32BufferAttribute(pos, 3));
    g.setAttribute("color", new THREE.Float32BufferAttribute(col, 3));
    return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true }));
  }
  function buildMarkers() {
    markerObjects.splice(0).forEach((o) => o.parent && o.parent.remove(o));
    const size = 0.12 * data.bounds.radius * mpu;
    for (const m of data.markers) {
      const node = linkNodes.get(data.links.indexOf(m.link)) || ground;
      if (!node) continue;
      const o = axesObject(m.frame, size);
      o.visible = $("toggle-markers").checked;
      if (node === ground) o.applyMatrix4(toThree(state.links[data.links.indexOf(m.link)]));
      node.add(o);
      markerObjects.push(o);
    }
    redraw();
  }
  function traceCurves() {
    const tab = data.table;
    if (!tab || !data.traces.length) return [];
    const frames = tab.x.map((x) => forward(x));
    return data.traces.map((tr) => frames.map((t) => {
      const m = t[tr.link], [a, b, c] = tr.point;
      return [0, 4, 8].map((r) => (m[r] * a + m[r + 1] * b + m[r + 2] * c + m[r + 3]) * mpu);
    }));
  }
  function buildTraces() {
    traceObjects.splice(0).forEach((o) => o.parent && o.parent.remove(o));
    if (!ground) return;
    for (const curve of traceCurves()) {
      const g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.Float32BufferAttribute(curve.flat(), 3));
      const line = new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0xd000d0 }));
      line.visible = $("toggle-traces").checked;
      ground.add(line);
      traceObjects.push(line);
    }
    redraw();
  }
  function gridObject() {
    // a floor grid under the whole motion, in the Ground frame's xy-plane
    const b = data.bounds;
    const size = 2.4 * b.radius * mpu;
    const grid = new THREE.GridHelper(size, 12, 0xb8bdc7, 0xd5d9e0);
    grid.rotation.x = Math.PI / 2;
    grid.position.set(b.center[0] * mpu, b.center[1] * mpu, (b.min[2] - 0.02 * b.radius) * mpu);
    grid.userData.floor = true;
    return grid;
  }
  function frameCamera() {
    // look at the centre of the whole motion's box from above (flat mechanisms) or at an
    // angle; back off until every corner of the box is inside the view, with a margin
    const b = data.bounds;
    const toThreeAxes = (p) => new THREE.Vector3(p[0], p[2], -p[1]).multiplyScalar(mpu);
    const c = toThreeAxes(b.center);
    const r = b.radius * mpu;
    const extent = [0, 1, 2].map((k) => b.max[k] - b.min[k]);
    const flat = extent[2] <= 0.2 * Math.max(...extent);
    const dir = (flat ? new THREE.Vector3(0.25, 1, 0.55) : new THREE.Vector3(1, 0.8, 1.1)).normalize();
    const right = new THREE.Vector3().crossVectors(new THREE.Vector3(0, 1, 0), dir).normalize();
    const up = new THREE.Vector3().crossVectors(dir, right);
    const aspect = Math.max(canvas.clientWidth / Math.max(canvas.clientHeight, 1), 1e-3);
    const tanV = Math.tan(camera.fov * Math.PI / 360) * 0.88;
    const tanH = tanV * aspect;
    let dist = 1e-9;
    for (const i of [0, 1]) for (const j of [0, 1]) for (const k of [0, 1]) {
      const q = toThreeAxes([i ? b.max[0] : b.min[0], j ? b.max[1] : b.min[1],
        k ? b.max[2] : b.min[2]]).sub(c);
      const depth = q.dot(dir); // towards the camera
      dist = Math.max(dist, depth + Math.abs(q.dot(right)) / tanH, depth + Math.abs(q.dot(up)) / tanV);
    }
    camera.position.copy(c).addScaledVector(dir, dist);
    camera.near = Math.max(dist - 2 * r, dist / 1000) / 2; camera.far = dist + 4 * r;
    camera.updateProjectionMatrix();
    controls.target.copy(c);
    controls.update();
    sun.position.set(c.x + r, c.y + 3 * r, c.z + 2 * r);
    sun.target.position.copy(c);
    scene.add(sun.target);
    redraw();
  }

  function decode(b64) {
    const text = atob(b64);
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    return bytes.buffer;
  }
  function loadModel(b64) {
    return new Promise((resolve, reject) => {
      new THREE.GLTFLoader().parse(decode(b64), "", (gltf) => {
        if (root) scene.remove(root);
        root = gltf.scene;
        const lights = [];
        root.traverse((o) => { if (o.isLight) lights.push(o); });
        lights.forEach((o) => o.parent.remove(o));
        linkNodes.clear();
        root.traverse((o) => {
          const assoc = gltf.parser.associations.get(o);
          if (!assoc || assoc.nodes === undefined) return;
          if (assoc.nodes === 0) ground = o;
          const k = assoc.nodes - 1; // node 0 is the root; then the drawn links in order
          if (k < 0 || k >= data.drawn.length) return;
          const i = data.links.indexOf(data.drawn[k]);
          o.matrixAutoUpdate = false;
          o.userData.linkName = data.drawn[k];
          linkNodes.set(i, o);
        });
        scene.add(root);
        redraw();
        if (ground) ground.add(gridObject());
        buildMarkers();
        buildTraces();
        resolve();
      }, (error) => reject(error));
    });
  }

  // ------------------------------------------------------------------ hover names
  const raycaster = new THREE.Raycaster();
  const pointer = new THREE.Vector2();
  canvas.addEventListener("pointermove", (event) => {
    const rect = canvas.getBoundingClientRect();
    pointer.set(((event.clientX - rect.left) / rect.width) * 2 - 1,
      -((event.clientY - rect.top) / rect.height) * 2 + 1);
    raycaster.setFromCamera(pointer, camera);
    const hits = root ? raycaster.intersectObject(root, true).filter((h) => h.object.isMesh) : [];
    const tip = $("linkc-hover");
    let name = null;
    for (let o = hits.length ? hits[0].object : null; o; o = o.parent) {
      if (o.userData.linkName) { name = o.userData.linkName; break; }
    }
    tip.hidden = !name;
    if (name) {
      tip.textContent = name;
      tip.style.left = event.clientX - rect.left + 14 + "px";
      tip.style.top = event.clientY - rect.top + 10 + "px";
    }
  });

  // ------------------------------------------------------------------ controls
  function buildControls() {
    $("linkc-mobility").textContent = String(data.mobility);
    const solver = {
      "tree": "exact (open chain)", "closed-form": "exact (closed form)",
      "numeric": "numeric (Newton from the last pose)", "table": "table of the motion",
      "server": "linkc serve (continuation from the last pose)",
    }[data.solver];
    $("linkc-solver").textContent = solver;
    const box = $("linkc-drivers");
    data.drivers.forEach((d, k) => {
      const row = document.createElement("label");
      row.className = "slider";
      const unit = d.kind === "R" ? "deg" : data.unit;
      const step = d.kind === "R" ? 0.1 : (d.max - d.min) / 1000 || 0.001;
      row.innerHTML = `<span class="name"></span><input type="range"><output id="value-${k}"></output>`;
      row.querySelector(".name").textContent = `${d.name} (${unit})`;
      const input = row.querySelector("input");
      input.dataset.variable = d.name;
      input.min = String(toSlider(d, d.min)); input.max = String(toSlider(d, d.max));
      input.step = String(step);
      input.value = String(toSlider(d, d.value));
      input.addEventListener("input", () => {
        pause();
        enqueue(() => setDrivers({ [d.name]: fromSlider(d, Number(input.value)) }));
      });
      box.appendChild(row);
    });
    const pbox = $("linkc-parameters");
    pbox.hidden = !data.parameters.length;
    data.parameters.forEach((p, k) => {
      const row = document.createElement("label");
      row.className = "slider";
      row.innerHTML = `<span class="name"></span><input type="range"><output id="param-value-${k}"></output>`;
      row.querySelector(".name").textContent = p.name;
      const input = row.querySelector("input");
      input.dataset.parameter = p.name;
      input.min = String(p.min); input.max = String(p.max);
      input.step = String((p.max - p.min) / 500);
      input.value = String(p.value);
      input.addEventListener("change", () => {
        enqueue(() => setParameters({ [p.name]: Number(input.value) }));
      });
      pbox.appendChild(row);
    });
    $("toggle-markers").checked = !!data.markersShown;
    $("toggle-markers").addEventListener("change", (e) => {
      markerObjects.forEach((o) => { o.visible = e.target.checked; });
      redraw();
    });
    $("toggle-traces").checked = data.traces.length > 0 && data.tracesShown;
    $("toggle-traces").disabled = !data.traces.length;
    $("toggle-traces").addEventListener("change", (e) => {
      traceObjects.forEach((o) => { o.visible = e.target.checked; });
      redraw();
    });
    const play = $("linkc-play");
    play.disabled = !data.motion;
    play.addEventListener("click", () => (state.playing ? pause() : start()));
  }
  function start() {
    if (!data.motion) return;
    state.playing = true;
    state.last = performance.now();
    $("linkc-play").textContent = "Pause";
  }
  function pause() {
    state.playing = false;
    $("linkc-play").textContent = "Play";
  }
  function driversAt(t) {
    const m = data.motion;
    const times = m.times;
    let f = 0;
    while (f + 2 < times.length && times[f + 1] <= t) f++;
    const span = times[f + 1] - times[f];
    const s = span > 0 ? Math.min(1, Math.max(0, (t - times[f]) / span)) : 0;
    return m.drivers[f].map((v, k) => v + s * (m.drivers[f + 1][k] - v));
  }
  let busy = false;
  function tick(now) {
    if (state.playing && !busy) {
      state.time = (state.time + (now - state.last) / 1000) % data.motion.cycleTime;
      state.last = now;
      const at = driversAt(state.time);
      const values = Object.fromEntries(data.drivers.map((d, k) => [d.name, at[k]]));
      busy = true;
      enqueue(() => setDrivers(values)).finally(() => { busy = false; });
    }
    resize();
    if (needsDraw) {
      needsDraw = false;
      renderer.render(scene, camera);
    }
    requestAnimationFrame(tick);
  }
  function resize() {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) ||
        canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
      renderer.setSize(w, h, false);
      camera.aspect = w / Math.max(h, 1);
      camera.updateProjectionMatrix();
      redraw();
    }
  }

  // ------------------------------------------------------------------ model watch (serve)
  function watch(version) {
    setInterval(async () => {
      try {
        const answer = await (await fetch("api/version")).json();
        if (answer.version !== version) window.location.reload();
      } catch (e) { /* the server is gone: keep the page */ }
    }, 700);
  }

  const ready = (async () => {
    if (/picture/.test(window.location.hash)) document.body.classList.add("picture");
    buildControls();
    await loadModel(data.gltf);
    resize();
    frameCamera();
    drawPose();
    requestAnimationFrame(tick);
    if (serverMode) watch(data.version);
    if (data.error) showMessage(data.error);
    document.body.dataset.ready = "true";
    return true;
  })();
  window.linkc = {
    ready,
    set: (values) => enqueue(() => setDrivers(values)),
    setParameters: (values) => enqueue(() => setParameters(values)),
    pose,
    idle: () => queue.then(() => true, () => true),
    play: start,
    pause,
    frames: () => renderer.info.render.frame, // frames drawn so far
    data,
  };
})();
