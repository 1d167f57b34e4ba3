// twodof animation player: builds the arms in a MeshCat viewer (three.js) from the data
// block written by twodof.viz.html and moves them along the frames. No network: every
// mesh and trajectory is in the page. window.twodof is the page's hook for tests and
// benchmarks (camera matrices, set the time, probe a point).
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("twodof-data").textContent);
  const THREE = MeshCat.THREE;
  const pane = document.getElementById("twodof-view");
  // no multisampling and no shadow maps: in software WebGL (no GPU, as in CI or a VM)
  // they cost most of the frame
  const renderer = new MeshCat.THREE.WebGLRenderer({antialias: false, alpha: true});
  renderer.shadowMap.enabled = false;
  pane.appendChild(renderer.domElement);
  const viewer = new MeshCat.Viewer(pane, true, renderer);
  // A: the first arm (the scene's size, the grid, the joint names); a sweep's variant of
  // other lengths is a second arm, each track names its own
  const F = D.t.length, A = D.arms[0];

  function bytes(s) {
    const bin = atob(s), u8 = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
    return u8.buffer;
  }
  const f32 = (s) => new Float32Array(bytes(s));
  function matrix(m) {           // 16 numbers, row-major
    return new THREE.Matrix4().set(...m);
  }

  // ------------------------------------------------------------------ the scene's look
  // the background is the page's (a CSS gradient behind a transparent canvas): meshcat's
  // gradient texture costs a full-screen textured pass per frame
  viewer.hide_background();
  viewer.set_property(["Axes"], "visible", false);
  const span = Math.max(2, Math.ceil(4 * A.scale));
  const grid = new THREE.GridHelper(span, Math.round(span / D.grid_step), 0x888888, 0xc8c8c8);
  grid.matrixAutoUpdate = false;
  grid.matrix.copy(matrix(A.grid));
  viewer.set_object(["Grid"], grid);

  // ------------------------------------------------------------------ geometry
  const meshGeo = D.arms.map((arm) => arm.meshes.map((m) => {
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(f32(m.v), 3));
    const buf = bytes(m.i);
    g.setIndex(new THREE.BufferAttribute(m.u16 ? new Uint16Array(buf) : new Uint32Array(buf), 1));
    g.computeVertexNormals();
    return g;
  }));
  function geometry(s, ai) {
    if (s.kind === "box") return new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]);
    if (s.kind === "sphere") return new THREE.SphereGeometry(s.size[0], 20, 14);
    if (s.kind === "cylinder") {
      const g = new THREE.CylinderGeometry(s.size[0], s.size[0], s.size[1], 28);
      g.rotateX(Math.PI / 2);          // three.js cylinders run along y, ours along z
      return g;
    }
    return meshGeo[ai][s.mesh];
  }
  // arms that nearly coincide would fight for the same pixels (a mottle of colours): each
  // arm's depth is biased towards the camera by its place in the list, so the first arm
  // is drawn where two are within the bias (a few mm at the view's distance) and another
  // shows where it stands out by more
  function material(role, color, order) {
    if (role === "reference")
      return new THREE.MeshLambertMaterial({color: 0x9a9a9a, transparent: true, opacity: 0.3,
                                            depthWrite: false});
    if (role === "rotor")
      return new THREE.MeshLambertMaterial({color: color.clone().lerp(new THREE.Color(1, 1, 1),
                                                                      0.45),
                                            emissive: color, emissiveIntensity: 0.25});
    return new THREE.MeshLambertMaterial({color: color, polygonOffset: true,
                                          polygonOffsetFactor: -1.0 * order,
                                          polygonOffsetUnits: -D.depth_bias * order});
  }
  function solid(s, mat, ai) {
    const m = new THREE.Mesh(geometry(s, ai), mat);
    m.matrixAutoUpdate = false;
    m.matrix.copy(matrix(s.pose));
    return m;
  }
  // the fixed base, drawn once (per arm)
  const base = new THREE.Group();
  D.arms.forEach((arm, ai) => {
    for (const s of arm.shapes) if (s.body < 0) {
      const c = new THREE.Color(...(s.color || [0.5, 0.5, 0.55]));
      base.add(solid(s, new THREE.MeshLambertMaterial({color: c}), ai));
    }
  });
  viewer.set_object(["twodof", "base"], base);

  // ------------------------------------------------------------------ the arms
  const DIST = 0xe6ab02;
  function arcArrow(radius, mat) {    // a 3/4 turn about the local z axis, head at the end
    const g = new THREE.Group();
    const arc = new THREE.Mesh(new THREE.TorusGeometry(radius, 0.09 * radius, 8, 40,
                                                       1.5 * Math.PI), mat);
    const head = new THREE.Mesh(new THREE.ConeGeometry(0.3 * radius, 0.6 * radius, 16), mat);
    head.position.set(0, -radius, 0);
    head.rotation.z = -Math.PI / 2;   // the cone's +y along the arc's tangent (+x) there
    g.add(arc, head);
    return g;
  }
  function lineArrow(length, mat) {   // along the local z axis
    const g = new THREE.Group();
    const shaft = new THREE.Mesh(new THREE.CylinderGeometry(0.04 * length, 0.04 * length,
                                                            0.7 * length, 12), mat);
    shaft.rotation.x = Math.PI / 2;
    shaft.position.z = 0.35 * length;
    const head = new THREE.Mesh(new THREE.ConeGeometry(0.12 * length, 0.3 * length, 16), mat);
    head.rotation.x = Math.PI / 2;
    head.position.z = 0.85 * length;
    g.add(shaft, head);
    return g;
  }
  function zTo(axis) {
    return new THREE.Quaternion().setFromUnitVectors(new THREE.Vector3(0, 0, 1),
                                                     new THREE.Vector3(...axis).normalize());
  }

  const tracks = D.tracks.map((tr, ti) => {
    const color = new THREE.Color(tr.color);
    const root = new THREE.Group();
    root.name = "arm" + ti;
    const mat = material(tr.role, color, D.tracks.length - ti);
    const TA = D.arms[tr.arm], bodies = [];
    for (let b = 0; b < TA.bodies; b++) {
      const g = new THREE.Group();
      g.name = "body" + b;
      root.add(g);
      bodies.push(g);
    }
    const shapes = tr.role === "rotor" ? TA.skeleton : TA.shapes;
    for (const s of shapes) if (s.body >= 0) bodies[s.body].add(solid(s, mat, tr.arm));
    const T = {tr: tr, arm: TA, root: root, bodies: bodies, poses: f32(tr.poses), q: f32(tr.q),
               payload: null, arrows: [], segments: tr.payload, dsegments: tr.disturbance};
    if (tr.payload.length) {
      const p = new THREE.Mesh(new THREE.SphereGeometry(1, 24, 16),
                               new THREE.MeshLambertMaterial({color: 0x333333}));
      p.position.set(...TA.flange[1]);
      p.visible = false;
      bodies[TA.flange[0]].add(p);
      T.payload = p;
    }
    if (tr.disturbance.length) {
      const dm = new THREE.MeshLambertMaterial({color: DIST, emissive: DIST,
                                                emissiveIntensity: 0.3});
      for (const j of TA.joints) {
        const g = j.type === "R" ? arcArrow(0.07 * TA.scale, dm) : lineArrow(0.15 * TA.scale, dm);
        const holder = new THREE.Group();
        holder.position.set(...j.origin);
        holder.quaternion.copy(zTo(j.axis));
        holder.add(g);
        holder.visible = false;
        bodies[j.body].add(holder);
        T.arrows.push({holder: holder, arrow: g, joint: j});
      }
    }
    // the scene tree's path names it in meshcat's controls, and must be unique
    viewer.set_object(["twodof", ti + " " + (tr.role === "robot" ? "" : tr.role + " ") +
                       tr.label], root);
    return T;
  });

  // ------------------------------------------------------------------ the camera
  // meshcat's scene is turned so that its z (the base frame's, up) is three.js's y; the
  // camera hangs under it, turned back, so the eye and target go through both frames
  const cam = viewer.camera;
  cam.fov = D.view.fov;
  cam.near = D.view.near;
  cam.far = D.view.far;
  function local(p) {
    viewer.scene.updateMatrixWorld(true);
    return cam.parent.worldToLocal(viewer.scene.localToWorld(new THREE.Vector3(...p)));
  }
  cam.position.copy(local(D.view.eye));
  viewer.controls.target.copy(local(D.view.target));
  viewer.controls.update();

  // ------------------------------------------------------------------ the page
  const $ = (id) => document.getElementById(id);
  const slider = $("twodof-time"), clock = $("twodof-clock"), playBtn = $("twodof-play");
  const speedSel = $("twodof-speed");
  slider.max = String(F - 1);
  $("twodof-title").textContent = D.title;
  const duration = D.t[F - 1];

  const marks = $("twodof-marks");
  for (const ev of D.events) {
    const m = document.createElement("div");
    m.className = "twodof-mark twodof-" + ev.kind;
    m.style.left = (100 * ev.t / Math.max(duration, 1e-9)) + "%";
    m.title = ev.text + " at t = " + ev.t + " s";
    const lab = document.createElement("span");
    lab.textContent = ev.kind + " " + ev.t + " s";
    m.appendChild(lab);
    marks.appendChild(m);
  }

  const legend = $("twodof-arms");
  function toggle(label, color, objs, checked, note) {
    const row = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.checked = checked;
    const sw = document.createElement("span");
    sw.className = "twodof-swatch";
    sw.style.background = color;
    const txt = document.createElement("span");
    txt.textContent = label + (note ? " — " + note : "");
    row.append(box, sw, txt);
    legend.appendChild(row);
    const apply = () => { for (const o of objs) o.visible = box.checked; render(); };
    box.addEventListener("change", apply);
    for (const o of objs) o.visible = checked;
    return box;
  }
  for (const T of tracks) {
    const tr = T.tr;
    const note = tr.until !== null && tr.until < duration ?
      "diverged at " + tr.until.toFixed(3) + " s" : "";
    if (tr.role !== "reference")
      T.box = toggle(tr.label, tr.color, [T.root], true, tr.role === "robot" ? note : "");
  }
  const refs = tracks.filter((T) => T.tr.role === "reference");
  if (refs.length)
    toggle("reference r (ghost)", "rgba(150,150,150,0.5)", refs.map((T) => T.root), true, "");
  if (D.events.some((e) => e.kind === "disturbance")) {
    const row = document.createElement("div");
    row.className = "twodof-note";
    row.textContent = "yellow arrows: the disturbance torque −Td on the joint, (2.1)";
    legend.appendChild(row);
  }
  for (const n of D.notes) {
    const row = document.createElement("div");
    row.className = "twodof-note";
    row.textContent = n;
    legend.appendChild(row);
  }

  // the joint values now, one row per arm
  const table = $("twodof-q");
  const head = table.insertRow();
  head.insertCell().textContent = "rad, m";
  A.joint_names.forEach((nm, j) => {
    const c = head.insertCell();      // long URDF names would widen the table: q1, q2, ...
    const unit = A.joint_types[j] === "P" ? " (m)" : "";
    c.textContent = (nm.length > 8 ? "q" + (j + 1) : nm) + unit;
    c.title = nm + (A.joint_types[j] === "P" ? " (m)" : " (rad)");
  });
  const cells = [];
  for (const T of tracks) {
    const row = table.insertRow();
    const c0 = row.insertCell();
    c0.textContent = T.tr.label;
    c0.style.color = T.tr.role === "reference" ? "#555" : T.tr.color;
    cells.push(A.joint_names.map(() => row.insertCell()));
  }

  // ------------------------------------------------------------------ moving
  let frame = 0, playing = false, t0 = 0, wall0 = 0, speed = 1;
  const stats = {work: [], interval: [], measure: false, renderOnly: false, last: null,
                 pixel: new Uint8Array(4)};

  function at(segments, t) {          // the last segment started at or before t
    let s = null;
    for (const x of segments) if (x[0] <= t + 1e-9) s = x;
    return s;
  }
  function apply(k) {
    const t = D.t[k];
    for (const T of tracks) {
      const B = T.arm.bodies, P = T.poses, o = k * B * 7;
      for (let b = 0; b < B; b++) {
        const i = o + 7 * b, g = T.bodies[b];
        g.position.set(P[i], P[i + 1], P[i + 2]);
        g.quaternion.set(P[i + 3], P[i + 4], P[i + 5], P[i + 6]);
      }
      const alive = !(T.tr.until !== null && t > T.tr.until);
      T.root.children.forEach((c) => { c.visible = alive; });
      if (T.payload) {
        const s = at(T.segments, t);
        T.payload.visible = !!(s && s[1] > 0);
        if (T.payload.visible)       // a ball whose size grows with the mass, within bounds
          T.payload.scale.setScalar(A.scale * Math.min(0.05, 0.022 * Math.cbrt(Math.max(s[1],
                                                                                     0.05))));
      }
      if (T.arrows.length) {
        const s = at(T.dsegments, t);
        for (const a of T.arrows) {
          const Td = s ? s[1][a.joint.index] : 0;
          a.holder.visible = Td !== 0;
          // the arrow shows -Td: the way the disturbance turns (pushes) the joint
          const flip = Td > 0 ? -1 : 1;
          a.arrow.scale.set(1, a.joint.type === "R" ? flip : 1, a.joint.type === "P" ? flip : 1);
        }
      }
    }
    tracks.forEach((T, r) => {
      const Q = T.q, n = A.joint_names.length;
      for (let j = 0; j < n; j++) {
        const v = Q[k * n + j];
        cells[r][j].textContent = (T.tr.until !== null && t > T.tr.until) ? "—" : v.toFixed(4);
      }
    });
    clock.textContent = "t = " + t.toFixed(2) + " s / " + duration.toFixed(2) + " s";
    slider.value = String(k);
    frame = k;
  }
  function render() {
    viewer.render();
  }
  function show(k) {
    apply(Math.max(0, Math.min(F - 1, k)));
    render();
  }
  function tick(now) {
    if (!playing) return;
    const w = performance.now();
    if (stats.measure && stats.last !== null) stats.interval.push(now - stats.last);
    stats.last = now;
    const t = t0 + speed * (now - wall0) / 1000;
    let k = Math.round(t * D.fps);
    if (k >= F - 1) { k = F - 1; }
    if (!stats.renderOnly) apply(k);
    render();
    if (stats.measure) {              // reading a pixel waits for the frame to be drawn
      const gl = viewer.renderer.getContext();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, stats.pixel);
      stats.work.push(performance.now() - w);
    }
    if (k >= F - 1) { pause(); return; }
    requestAnimationFrame(tick);
  }
  function play() {
    if (playing) return;
    if (frame >= F - 1) frame = 0;
    playing = true;
    playBtn.textContent = "❚❚";
    playBtn.title = "pause (space)";
    t0 = D.t[frame];
    stats.last = null;
    requestAnimationFrame((now) => { wall0 = now; tick(now); });
  }
  function pause() {
    playing = false;
    playBtn.textContent = "▶";
    playBtn.title = "play (space)";
  }
  playBtn.addEventListener("click", () => (playing ? pause() : play()));
  function seek(k) {                  // a playing animation goes on from there
    k = Math.max(0, Math.min(F - 1, k));
    if (playing) { t0 = D.t[k]; wall0 = performance.now(); }
    show(k);
  }
  slider.addEventListener("input", () => seek(parseInt(slider.value, 10)));
  speedSel.addEventListener("change", () => {
    const t = D.t[frame];
    speed = parseFloat(speedSel.value);
    t0 = t; wall0 = performance.now();
  });
  document.addEventListener("keydown", (e) => {   // a focused button or list keeps its own
    if (e.code !== "Space" || ["BUTTON", "SELECT"].includes(e.target.tagName)) return;
    e.preventDefault();
    playing ? pause() : play();
  });
  window.addEventListener("resize", () => render());

  // ------------------------------------------------------------------ the hook
  let probeState = null;
  window.twodof = {
    frames: F, fps: D.fps, duration: duration, tracks: D.tracks.map((t) => t.label),
    roles: D.tracks.map((t) => t.role),
    get frame() { return frame; },
    get time() { return D.t[frame]; },
    get playing() { return playing; },
    setFrame: (k) => seek(k),
    setTime: (t) => seek(Math.round(t * D.fps)),
    play: play, pause: pause,
    // view: base-frame (scene) coordinates to the camera's; projection: camera to clip
    // coordinates; the canvas's place on the page (CSS pixels)
    camera: function () {
      viewer.scene.updateMatrixWorld(true);
      const view = cam.matrixWorld.clone().invert().multiply(viewer.scene.matrixWorld);
      const r = viewer.renderer.domElement.getBoundingClientRect();
      return {view: view.elements.slice(), projection: cam.projectionMatrix.elements.slice(),
              left: r.left, top: r.top, width: r.width, height: r.height};
    },
    // only a red dot at joint `point` (an index) or at the flange ("flange") of arm `ti`,
    // placed by the arm's body frames as the animation moves them; probe(null) undoes it
    probe: function (ti, point) {
      if (probeState) {
        for (const [o, v] of probeState.hidden) o.visible = v;
        probeState.dot.parent.remove(probeState.dot);
        document.body.classList.remove("twodof-probe");
        probeState = null;
      }
      if (ti === null || ti === undefined) { render(); return; }
      const T = tracks[ti];
      const hidden = [];
      viewer.scene.traverse((o) => {
        if (o.isMesh || o.isLine || o.isLineSegments) { hidden.push([o, o.visible]); o.visible = false; }
      });
      hidden.push([T.root, T.root.visible]);
      const dot = new THREE.Mesh(new THREE.SphereGeometry(0.012 * A.scale, 16, 12),
                                 new THREE.MeshBasicMaterial({color: 0xff0000, depthTest: false}));
      let body, p;
      if (point === "flange") { body = T.arm.flange[0]; p = T.arm.flange[1]; }
      else { body = T.arm.joints[point].body; p = T.arm.joints[point].origin; }
      dot.position.set(...p);
      T.bodies[body].add(dot);
      T.root.visible = true;
      document.body.classList.add("twodof-probe");    // no legend or time bar over it
      probeState = {hidden: hidden, dot: dot};
      render();
    },
    measure: function (on, renderOnly) {
      stats.measure = !!on; stats.renderOnly = !!renderOnly;
      stats.work = []; stats.interval = [];
    },
    stats: () => ({work: stats.work.slice(), interval: stats.interval.slice()}),
    viewer: viewer,
    ready: false,
  };
  show(0);
  window.twodof.readyAt = performance.now();    // ms since the page started loading
  window.twodof.ready = true;
})();
