// motif view: draws the page data (service/viewer/view_data.h) with three.js r111.
// World frame: x forward, y left, z up (the robot's convention); poses [x,y,z,qw,qx,qy,qz].
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("motif-data").textContent);
  if (data.format !== "motif-view 1") throw new Error("unknown page data format " + data.format);

  // ---- options from the address: #t=1.5&collision=1&play=0 ----
  var options = {};
  (location.hash || "").replace(/^#/, "").split("&").forEach(function (kv) {
    var p = kv.split("=");
    if (p[0]) options[p[0]] = p.length > 1 ? decodeURIComponent(p[1]) : "1";
  });

  var times = data.frames.t;
  var t0 = times[0], t1 = times[times.length - 1];
  var duration = Math.max(t1 - t0, 1e-9);

  // ---- renderer, camera, controls, lights, floor ----
  var view = document.getElementById("view");
  var renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.appendChild(renderer.domElement);
  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeef1f5);
  var camera = new THREE.PerspectiveCamera(data.camera.fov, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  camera.position.fromArray(data.camera.position);
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.fromArray(data.camera.target);
  controls.screenSpacePanning = true;
  controls.enableKeys = false;
  if (options.camera) {  // #camera=x,y,z,tx,ty,tz
    var cv = options.camera.split(",").map(Number);
    if (cv.length === 6 && cv.every(isFinite)) { camera.position.set(cv[0], cv[1], cv[2]); controls.target.set(cv[3], cv[4], cv[5]); }
  }
  controls.update();
  controls.addEventListener("change", requestDraw);

  var hemi = new THREE.HemisphereLight(0xffffff, 0x8d929c, 0.8);
  hemi.position.set(0, 0, 1);
  scene.add(hemi);
  var sun = new THREE.DirectionalLight(0xffffff, 0.65);
  sun.position.set(2.0, 1.2, 4.0);
  scene.add(sun);
  var grid = new THREE.GridHelper(4, 40, 0xc2c7cf, 0xd9dde3);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);

  // ---- bodies ----
  function quaternion(a, i) { return new THREE.Quaternion(a[i + 4], a[i + 5], a[i + 6], a[i + 3]); }

  function material(color, kind) {
    var c = new THREE.Color(color[0], color[1], color[2]);
    if (kind === "collision")
      return new THREE.MeshBasicMaterial({ color: c, transparent: true, opacity: color[3], depthWrite: false });
    return new THREE.MeshStandardMaterial({ color: c, roughness: 0.65, metalness: 0.05,
                                             transparent: color[3] < 1, opacity: color[3] });
  }

  var meshGeometries = [];
  function meshGeometry(index) {
    if (!meshGeometries[index]) {
      var g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.Float32BufferAttribute(data.meshes[index].positions, 3));
      g.computeVertexNormals();
      meshGeometries[index] = g;
    }
    return meshGeometries[index];
  }

  function shapeObject(s, kind) {
    var m = material(s.color, kind), obj;
    var r = s.size[0], len = s.size[1];
    if (s.type === "box") obj = new THREE.Mesh(new THREE.BoxBufferGeometry(s.size[0], s.size[1], s.size[2]), m);
    else if (s.type === "sphere") obj = new THREE.Mesh(new THREE.SphereBufferGeometry(r, 24, 16), m);
    else if (s.type === "cylinder" || s.type === "capsule") {
      var g = new THREE.CylinderBufferGeometry(r, r, len, 28);
      g.rotateX(Math.PI / 2);  // three.js cylinders run along y, ours along z
      obj = new THREE.Mesh(g, m);
      if (s.type === "capsule") {
        var group = new THREE.Group();
        group.add(obj);
        [-1, 1].forEach(function (side) {
          var cap = new THREE.Mesh(new THREE.SphereBufferGeometry(r, 20, 12), m);
          cap.position.z = side * len / 2;
          group.add(cap);
        });
        obj = group;
      }
    } else if (s.type === "mesh") {
      obj = new THREE.Mesh(meshGeometry(s.mesh), m);
      obj.scale.set(s.size[0], s.size[1], s.size[2]);
    } else throw new Error("unknown shape type " + s.type);
    obj.position.set(s.pose[0], s.pose[1], s.pose[2]);
    obj.quaternion.copy(quaternion(s.pose, 0));
    return obj;
  }

  var visualGroups = { robot: [], other: [] }, collisionGroups = [];
  var bodies = data.bodies.map(function (b) {
    var group = new THREE.Group();
    group.name = b.name;
    var visual = new THREE.Group(), collision = new THREE.Group();
    b.visual.forEach(function (s) { visual.add(shapeObject(s, "visual")); });
    b.collision.forEach(function (s) { collision.add(shapeObject(s, "collision")); });
    collision.visible = false;
    group.add(visual);
    group.add(collision);
    scene.add(group);
    (b.role === "robot" ? visualGroups.robot : visualGroups.other).push(visual);
    collisionGroups.push(collision);
    return { data: b, group: group, track: data.frames.poses[b.track] };
  });

  // Pose of a track at a fractional frame index (linear position, spherical rotation).
  var qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
  function applyPose(track, f, obj) {
    if (track.length === 7) {
      obj.position.set(track[0], track[1], track[2]);
      obj.quaternion.copy(quaternion(track, 0));
      return;
    }
    var n = track.length / 7, i = Math.min(Math.floor(f), n - 1), j = Math.min(i + 1, n - 1), a = f - i;
    var pi = 7 * i, pj = 7 * j;
    obj.position.set(track[pi] + a * (track[pj] - track[pi]), track[pi + 1] + a * (track[pj + 1] - track[pi + 1]),
                     track[pi + 2] + a * (track[pj + 2] - track[pi + 2]));
    qa.copy(quaternion(track, pi));
    qb.copy(quaternion(track, pj));
    THREE.Quaternion.slerp(qa, qb, obj.quaternion, a);
  }

  // ---- the task path in L2's frame ----
  var taskFrame = new THREE.Group(), taskAxes = new THREE.Group();  // L2's frame, then F in it
  scene.add(taskFrame);
  taskFrame.add(taskAxes);
  if (data.task && data.task.rotation) taskAxes.quaternion.copy(quaternion([0, 0, 0].concat(data.task.rotation), 0));
  var taskParts = {};
  var task = data.task;
  function v3(a) { return new THREE.Vector3(a[0], a[1], a[2]); }

  function pathTube(points, radius, color, opacity) {
    // Repeated points (an object standing still) would make the centripetal curve undefined.
    var pts = [];
    points.map(v3).forEach(function (p) { if (!pts.length || pts[pts.length - 1].distanceTo(p) > 1e-4) pts.push(p); });
    if (pts.length < 2) return new THREE.Group();
    var curve = new THREE.CatmullRomCurve3(pts, false, "centripetal");
    var g = new THREE.TubeBufferGeometry(curve, Math.min(4 * pts.length, 1200), radius, 6, false);
    return new THREE.Mesh(g, new THREE.MeshStandardMaterial({ color: color, roughness: 0.5,
                                                              transparent: opacity < 1, opacity: opacity }));
  }

  // μ ± 2σ: at every sample the section of the ellipsoid (semi-axes 2σ along L2's axes) by
  // the plane normal to the mean path: radius 1 / sqrt(Σ n_k² / (2σ_k)²) in direction n.
  function sigmaTube(mean, std) {
    var rings = [], seg = 24, step = Math.max(1, Math.floor(mean.length / 240));
    var idx = [];
    for (var i = 0; i < mean.length; i += step) idx.push(i);
    if (idx[idx.length - 1] !== mean.length - 1) idx.push(mean.length - 1);
    var normal = null, positions = [], index = [];
    idx.forEach(function (i, k) {
      var a = v3(mean[Math.max(0, i - step)]), b = v3(mean[Math.min(mean.length - 1, i + step)]);
      var tangent = b.sub(a);
      if (tangent.lengthSq() < 1e-12) tangent = rings.length ? rings[rings.length - 1].t.clone() : new THREE.Vector3(0, 0, 1);
      tangent.normalize();
      if (!normal) {
        normal = Math.abs(tangent.z) < 0.9 ? new THREE.Vector3(0, 0, 1) : new THREE.Vector3(1, 0, 0);
      }
      normal.sub(tangent.clone().multiplyScalar(normal.dot(tangent))).normalize();  // parallel transport
      var binormal = new THREE.Vector3().crossVectors(tangent, normal);
      var c = v3(mean[i]), s = std[i];
      for (var j = 0; j < seg; ++j) {
        var th = 2 * Math.PI * j / seg;
        var n = normal.clone().multiplyScalar(Math.cos(th)).add(binormal.clone().multiplyScalar(Math.sin(th)));
        var q = 0;
        for (var d = 0; d < 3; ++d) { var ax = Math.max(2 * s[d], 1e-4); q += n.getComponent(d) * n.getComponent(d) / (ax * ax); }
        var p = c.clone().add(n.multiplyScalar(1 / Math.sqrt(q)));
        positions.push(p.x, p.y, p.z);
      }
      rings.push({ t: tangent });
      if (k > 0) {
        var o0 = (k - 1) * seg, o1 = k * seg;
        for (var jj = 0; jj < seg; ++jj) {
          var jn = (jj + 1) % seg;
          index.push(o0 + jj, o1 + jj, o1 + jn, o0 + jj, o1 + jn, o0 + jn);
        }
      }
    });
    var g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.Float32BufferAttribute(positions, 3));
    g.setIndex(index);
    g.computeVertexNormals();
    var group = new THREE.Group();
    group.add(new THREE.Mesh(g, new THREE.MeshStandardMaterial({ color: 0x3b82c4, transparent: true, opacity: 0.16,
                                                                  side: THREE.DoubleSide, depthWrite: false })));
    group.add(new THREE.LineSegments(new THREE.WireframeGeometry(g),
                                     new THREE.LineBasicMaterial({ color: 0x3b82c4, transparent: true, opacity: 0.12 })));
    return group;
  }

  function markers(points, radius, color) {
    var group = new THREE.Group();
    points.forEach(function (p) {
      var m = new THREE.Mesh(new THREE.SphereBufferGeometry(radius, 18, 12),
                             new THREE.MeshStandardMaterial({ color: color, roughness: 0.4 }));
      m.position.copy(v3(p));
      group.add(m);
    });
    return group;
  }

  var cursor = null;
  if (task) {
    taskParts.tube = sigmaTube(task.mean, task.std);
    taskParts.mean = pathTube(task.mean, 0.0015, 0x3b82c4, 0.9);
    if (task.initial_x) taskParts.initial = pathTube(task.initial_x, 0.0025, 0x8a8a8a, 1.0);
    taskParts.optimised = pathTube(task.x, 0.0035, 0xd62780, 1.0);
    taskParts.via = new THREE.Group();
    taskParts.via.add(markers(task.via.optimised, 0.011, 0xd62780));
    taskParts.via.add(markers(task.via.initial, 0.008, 0x8a8a8a));
    cursor = new THREE.Mesh(new THREE.SphereBufferGeometry(0.007, 16, 10),
                            new THREE.MeshBasicMaterial({ color: 0x111111 }));
    Object.keys(taskParts).forEach(function (k) { taskAxes.add(taskParts[k]); });
    taskAxes.add(cursor);
  }

  // ---- labels of the linked objects and obstacles ----
  var labels = [];
  bodies.forEach(function (b) {
    var d = b.data, text = d.slot ? d.slot + " " + d.name : d.role === "obstacle" ? d.name : "";
    if (!text) return;
    var top = new THREE.Box3().setFromObject(b.group.children[0]);  // body frame: pose not set yet
    var el = document.createElement("div");
    el.textContent = text;
    el.style.cssText = "position:absolute;pointer-events:none;font-size:12px;padding:1px 4px;border-radius:3px;" +
                       "background:rgba(255,255,255,0.8);color:#222;white-space:nowrap;transform:translate(-50%,-100%)";
    view.appendChild(el);
    labels.push({ el: el, body: b, height: top.isEmpty() ? 0.1 : top.max.z + 0.02 });
  });

  // ---- info panel: summary, legend, toggles ----
  function fmt(v, digits) { return typeof v === "number" ? v.toFixed(digits) : "–"; }
  document.getElementById("name").textContent = data.name;
  var lines = ((data.summary || {}).lines || []).slice();
  (data.warnings || []).forEach(function (w) { lines.push("⚠ " + w); });
  document.getElementById("summary").innerHTML = lines.map(function (l) {
    var d = document.createElement("div"); d.className = "row"; d.textContent = l; return d.outerHTML;
  }).join("");

  var toggles = document.getElementById("toggles");
  function toggle(label, color, on, apply) {
    var l = document.createElement("label"), box = document.createElement("input");
    box.type = "checkbox";
    box.checked = on;
    box.addEventListener("change", function () { apply(box.checked); requestDraw(); });
    l.appendChild(box);
    if (color) {
      var sw = document.createElement("span"); sw.className = "swatch"; sw.style.background = color; l.appendChild(sw);
    }
    l.appendChild(document.createTextNode(label));
    toggles.appendChild(l);
    apply(on);
    return box;
  }
  function setAll(list, on) { list.forEach(function (o) { o.visible = on; }); }
  toggle("robot", "", options.robot !== "0", function (on) { setAll(visualGroups.robot, on); });
  toggle("table and objects", "", true, function (on) { setAll(visualGroups.other, on); });
  toggle("collision geometry", "#ff8c00", options.collision === "1", function (on) { setAll(collisionGroups, on); });
  if (task) {
    toggle(task.label || "path (L1 in L2)", "#d62780", true, function (on) { taskParts.optimised.visible = on; cursor.visible = on; });
    if (taskParts.initial)
      toggle(task.initial_label || "initial path", "#8a8a8a", true, function (on) { taskParts.initial.visible = on; });
    toggle("μ ± 2σ of the primitive", "#3b82c4", true, function (on) { taskParts.tube.visible = on; taskParts.mean.visible = on; });
    if (task.via.optimised.length)
      toggle("via-points (optimised, initial)", "#d62780", true, function (on) { taskParts.via.visible = on; });
  }
  toggle("labels", "", true, function (on) { labels.forEach(function (l) { l.el.style.display = on ? "" : "none"; }); });

  // Camera presets: the opening view, and close up on the task path.
  function frameBox(box) {
    var c = box.getCenter(new THREE.Vector3()), r = Math.max(0.08, box.getSize(new THREE.Vector3()).length() / 2);
    var dir = camera.position.clone().sub(controls.target).normalize();
    controls.target.copy(c);
    camera.position.copy(c).add(dir.multiplyScalar(1.15 * r / Math.sin(camera.fov * Math.PI / 360)));
    controls.update();
    requestDraw();
  }
  function focusTask() {
    taskFrame.updateMatrixWorld(true);
    var box = new THREE.Box3().setFromObject(taskParts.tube);
    box.union(new THREE.Box3().setFromObject(taskParts.optimised));
    if (taskParts.initial) box.union(new THREE.Box3().setFromObject(taskParts.initial));
    frameBox(box);
  }
  var presets = document.createElement("div");
  presets.className = "row";
  function presetButton(text, action) {
    var b = document.createElement("button");
    b.type = "button"; b.textContent = text; b.style.marginRight = "6px";
    b.addEventListener("click", action);
    presets.appendChild(b);
  }
  presetButton("whole scene", function () {
    camera.position.fromArray(data.camera.position); controls.target.fromArray(data.camera.target);
    controls.update(); requestDraw();
  });
  if (task) presetButton("task path close up", focusTask);
  toggles.appendChild(presets);

  // ---- plots under the slider: clearance over time, state-chart nodes ----
  var clearanceCanvas = document.getElementById("clearance"), nodesCanvas = document.getElementById("nodes");
  if (!data.nodes || !data.nodes.length) nodesCanvas.style.display = "none";
  if (!data.clearance) clearanceCanvas.style.display = "none";

  function sizeCanvas(c) {
    var r = window.devicePixelRatio || 1, w = c.clientWidth, h = c.clientHeight;
    if (c.width !== Math.round(w * r) || c.height !== Math.round(h * r)) { c.width = Math.round(w * r); c.height = Math.round(h * r); }
    var ctx = c.getContext("2d");
    ctx.setTransform(r, 0, 0, r, 0, 0);
    return { ctx: ctx, w: w, h: h };
  }
  var plotLeft = 58, plotRight = 12;
  function timeToX(t, w) { return plotLeft + (w - plotLeft - plotRight) * (t - t0) / duration; }

  function drawClearance(now) {
    var c = data.clearance;
    if (!c) return;
    var p = sizeCanvas(clearanceCanvas), ctx = p.ctx, w = p.w, h = p.h, top = 6, bottom = h - 16;
    ctx.clearRect(0, 0, w, h);
    var lo = Math.min(0, c.required), hi = c.required;
    [c.values, c.initial || []].forEach(function (v) { v.forEach(function (x) { if (x !== null) { lo = Math.min(lo, x); hi = Math.max(hi, x); } }); });
    hi = hi + 0.05 * (hi - lo || 1);
    function y(v) { return bottom - (bottom - top) * (v - lo) / (hi - lo); }
    ctx.strokeStyle = "#c9ced6"; ctx.lineWidth = 1;
    ctx.strokeRect(plotLeft, top, w - plotLeft - plotRight, bottom - top);
    ctx.fillStyle = "#556"; ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "right";
    ctx.fillText(hi.toFixed(3), plotLeft - 4, top + 9);
    ctx.fillText(lo.toFixed(3), plotLeft - 4, bottom);
    ctx.save(); ctx.translate(12, (top + bottom) / 2); ctx.rotate(-Math.PI / 2); ctx.textAlign = "center";
    ctx.fillText("clearance m", 0, 0); ctx.restore();
    if (c.label) { ctx.textAlign = "left"; ctx.fillStyle = "#556"; ctx.fillText(c.label, plotLeft + 5, bottom - 4); }
    ctx.textAlign = "left";
    ctx.fillText(t0.toFixed(2) + " s", plotLeft, h - 3);
    ctx.textAlign = "right";
    ctx.fillText(t1.toFixed(2) + " s", w - plotRight, h - 3);
    function line(v, color, dash, width) {
      ctx.strokeStyle = color; ctx.setLineDash(dash); ctx.lineWidth = width; ctx.beginPath();
      var pen = false;
      for (var i = 0; i < v.length; ++i) {
        if (v[i] === null) { pen = false; continue; }
        var X = timeToX(c.t[i], w), Y = y(v[i]);
        if (pen) ctx.lineTo(X, Y); else ctx.moveTo(X, Y);
        pen = true;
      }
      ctx.stroke(); ctx.setLineDash([]);
    }
    line(c.t.map(function () { return c.required; }), "#d33", [5, 4], 1);
    if (c.initial) line(c.initial, "#8a8a8a", [4, 3], 1.5);
    line(c.values, "#d62780", [], 2);
    var X = timeToX(now, w);
    ctx.strokeStyle = "#111"; ctx.lineWidth = 1; ctx.beginPath(); ctx.moveTo(X, top); ctx.lineTo(X, bottom); ctx.stroke();
    var k = nearest(c.t, now), val = c.values[k];
    ctx.textAlign = X > w - 160 ? "right" : "left"; ctx.fillStyle = "#111";
    ctx.fillText((val === null ? "–" : val.toFixed(4) + " m") + "  (required " + c.required.toFixed(3) + ")",
                 X + (X > w - 160 ? -5 : 5), top + 11);
  }

  var nodeColors = ["#8ecae6", "#ffb703", "#90be6d", "#f28482", "#b8b8ff", "#f7c59f", "#84a59d"];
  function currentNode(now) {
    var name = "";
    (data.nodes || []).forEach(function (n) { if (now >= n.t0 && now <= n.t1) name = n.name; });
    return name;
  }
  function drawNodes(now) {
    if (!data.nodes || !data.nodes.length) return;
    var p = sizeCanvas(nodesCanvas), ctx = p.ctx, w = p.w, h = p.h;
    ctx.clearRect(0, 0, w, h);
    ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
    data.nodes.forEach(function (n, i) {
      var a = timeToX(n.t0, w), b = timeToX(n.t1, w), on = now >= n.t0 && now <= n.t1;
      ctx.fillStyle = nodeColors[i % nodeColors.length]; ctx.globalAlpha = on ? 1 : 0.45;
      ctx.fillRect(a, 2, Math.max(1, b - a), h - 4);
      ctx.globalAlpha = 1; ctx.fillStyle = "#222";
      if (b - a > 30) ctx.fillText(n.name, (a + b) / 2, h / 2);
    });
    ctx.fillStyle = "#556"; ctx.textAlign = "right"; ctx.fillText("node", plotLeft - 4, h / 2);
  }

  // ---- time ----
  function nearest(list, t) {
    var lo = 0, hi = list.length - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (list[mid] <= t) lo = mid; else hi = mid; }
    return Math.abs(list[hi] - t) < Math.abs(list[lo] - t) ? hi : lo;
  }
  function fractionalFrame(t) {
    var lo = 0, hi = times.length - 1;
    if (t <= times[0]) return 0;
    if (t >= times[hi]) return hi;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (times[mid] <= t) lo = mid; else hi = mid; }
    var span = times[hi] - times[lo];
    return lo + (span > 0 ? (t - times[lo]) / span : 0);
  }

  var now = t0, playing = true;
  if (options.t !== undefined) { now = Math.min(t1, Math.max(t0, parseFloat(options.t) || 0)); playing = false; }
  if (options.play === "0") playing = false;
  var slider = document.getElementById("slider"), playButton = document.getElementById("play");
  slider.max = String(Math.max(1, Math.round(duration * 1000)));
  slider.addEventListener("input", function () { now = t0 + Number(slider.value) / 1000; setPlaying(false); requestDraw(); });
  function setPlaying(on) { playing = on; playButton.textContent = on ? "❚❚ pause" : "▶ play"; if (on) requestDraw(); }
  playButton.addEventListener("click", function () { if (!playing && now >= t1) now = t0; setPlaying(!playing); });
  window.addEventListener("keydown", function (ev) {
    if (ev.code === "Space") { ev.preventDefault(); playButton.click(); }
    else if (ev.code === "ArrowRight" || ev.code === "ArrowLeft") {
      var f = Math.round(fractionalFrame(now)) + (ev.code === "ArrowRight" ? 1 : -1);
      now = times[Math.max(0, Math.min(times.length - 1, f))]; setPlaying(false); requestDraw();
    }
  });
  setPlaying(playing);

  function setTime(t) {
    var f = fractionalFrame(t);
    bodies.forEach(function (b) { applyPose(b.track, f, b.group); });
    if (task) {
      if (task.frame >= 0) applyPose(bodies[task.frame].track, f, taskFrame);
      var k = nearest(task.t, t);
      cursor.position.copy(v3(task.x[k]));
    }
    slider.value = String(Math.round((t - t0) * 1000));
    var node = currentNode(t);
    document.getElementById("time").textContent = "t = " + t.toFixed(2) + " / " + t1.toFixed(2) + " s" + (node ? " · " + node : "");
    document.body.setAttribute("data-time", t.toFixed(4));
  }

  function resize() {
    var w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = w + "px";
    renderer.domElement.style.height = h + "px";
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
    requestDraw();
  }
  window.addEventListener("resize", resize);

  var projected = new THREE.Vector3();
  function placeLabels() {
    var w = view.clientWidth, h = view.clientHeight;
    labels.forEach(function (l) {
      projected.set(0, 0, l.height);
      l.body.group.localToWorld(projected);
      projected.project(camera);
      var hidden = projected.z > 1 || projected.x < -1 || projected.x > 1 || projected.y < -1 || projected.y > 1;
      l.el.style.visibility = hidden ? "hidden" : "visible";
      l.el.style.left = ((projected.x + 1) / 2 * w) + "px";
      l.el.style.top = ((1 - projected.y) / 2 * h) + "px";
    });
  }

  var pending = false, last = null, rendered = 0;
  function requestDraw() { if (!pending) { pending = true; requestAnimationFrame(frame); } }
  function frame(stamp) {
    pending = false;
    if (playing && last !== null) {
      now += Math.min(0.1, (stamp - last) / 1000);
      if (now > t1) now = t0;
    }
    last = playing ? stamp : null;
    setTime(now);
    renderer.render(scene, camera);
    placeLabels();
    drawClearance(now);
    drawNodes(now);
    ++rendered;
    if (rendered === 3 && document.body.getAttribute("data-state") === "loading") {
      document.body.setAttribute("data-state", "ready");
      console.log("motif-view ready: " + bodies.length + " bodies, " + times.length + " frames, view " +
                  view.clientWidth + "x" + view.clientHeight + ", t " + now.toFixed(4));
    }
    document.body.setAttribute("data-frames", String(rendered));
    if (playing || rendered < 3) requestDraw();
  }
  resize();
  setTime(now);
  if (task && options.focus === "task") focusTask();
})();
