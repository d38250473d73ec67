(function () {
  "use strict";
  var MARK = "@@dffsm-blob:";
  var pane = document.getElementById("meshcat-pane");
  var viewer = new MeshCat.Viewer(pane);
  window.viewer = viewer;
  var blobs = [];
  var handle = viewer.handle_command.bind(viewer);
  viewer.handle_command = function (cmd) {
    var o = cmd && cmd.object && cmd.object.object;
    if (o && typeof o.data === "string" && o.data.indexOf(MARK) === 0) {
      o.data = blobs[Number(o.data.slice(MARK.length))];
    }
    handle(cmd);
    if (o && o.type === "_meshfile_object") { fixMaterials(cmd.path); }
  };
  // meshcat merges the meshes of a mesh file into one geometry with one group per
  // mesh, but keeps a mesh with several materials as a nested array, which three.js
  // skips (parts of the UR5 links vanish): keep the first material of each such mesh.
  function fixMaterials(path) {
    var parts = path.split("/").filter(function (s) { return s.length > 0; });
    var node = viewer.scene_tree.find(parts.concat(["<object>"])).object;
    node.traverse(function (obj) {
      if (Array.isArray(obj.material)) {
        obj.material = obj.material.map(function (m) { return Array.isArray(m) ? m[0] : m; });
      }
      // near-black parts would vanish against the dark background: lift them to dark grey
      [].concat(obj.material || []).forEach(function (m) {
        if (m && m.color && m.color.r + m.color.g + m.color.b < 0.45) {
          m.color.setRGB(0.2, 0.21, 0.23);
        }
      });
    });
  }
  var el = function (id) { return document.getElementById(id); };
  var state = { info: null, traces: [], scanned: -1e9, legend: false, aimed: false };
  function fail(message) {
    el("dffsm-error").textContent = String(message);
    window.dffsm.error = String(message);
  }
  function scan(now) {
    state.scanned = now;
    var traces = [];
    viewer.scene.traverse(function (obj) {
      var u = obj.userData || {};
      if (u.dffsm_info) { state.info = u.dffsm_info; }
      if (u.dffsm_trace && obj.geometry) { traces.push(obj); }
    });
    state.traces = traces;
  }
  function count(times, t) {  // number of trace points with time <= t
    var lo = 0, hi = times.length;
    while (lo < hi) {
      var mid = (lo + hi) >> 1;
      if (times[mid] <= t + 1e-6) { lo = mid + 1; } else { hi = mid; }
    }
    return Math.max(lo, 1);
  }
  function clipTime() { return viewer.animator ? (viewer.animator.time || 0) : 0; }
  function legend(info) {
    var box = el("dffsm-legend");
    box.textContent = "";
    (info.legend || []).forEach(function (item) {
      var row = document.createElement("div");
      var key = document.createElement("span");
      key.className = "dffsm-key";
      key.style.background = item.colour;
      row.appendChild(key);
      row.appendChild(document.createTextNode(item.label));
      box.appendChild(row);
    });
    el("dffsm-title").textContent = info.title || "";
    document.title = info.title || document.title;
    if (info.diverged) { el("dffsm-error").textContent = "diverged: " + info.diverged; }
    if (info.com_drift_m !== undefined) {
      el("dffsm-com").textContent = "CoM drift over the run: " +
        info.com_drift_m.toExponential(1) + " m";
    }
    state.legend = true;
  }
  function tick(now) {
    requestAnimationFrame(tick);
    if (!state.info || now - state.scanned > 1000) { scan(now); }
    if (state.info && state.info.camera_target && !state.aimed && viewer.controls) {
      var c = state.info.camera_target;  // meshcat (z up) -> three.js world (y up)
      viewer.controls.target.set(c[0], c[2], -c[1]);
      viewer.controls.update();
      viewer.set_dirty();
      state.aimed = true;
    }
    var t = clipTime();
    var dirty = false;
    state.traces.forEach(function (obj) {
      var n = count(obj.userData.dffsm_trace.times, t);
      if (obj.geometry.drawRange.count !== n) { obj.geometry.setDrawRange(0, n); dirty = true; }
    });
    if (dirty) { viewer.set_dirty(); }
    var info = state.info;
    if (info) {
      if (!state.legend) { legend(info); }
      var ts = info.t0 + t * info.speed;
      el("dffsm-time").textContent = "t = " + ts.toFixed(2) + " s / " + info.t1.toFixed(2) + " s";
      el("dffsm-note").textContent = (info.speed !== 1 ? "speed x" + info.speed + " \u00b7 " : "") +
        "space: play/pause \u00b7 scrub: Open Controls \u203a Animations";
    }
  }
  window.dffsm = {
    viewer: viewer, ready: false, error: null,
    clipTime: clipTime,
    simTime: function () {
      return state.info ? state.info.t0 + clipTime() * state.info.speed : NaN;
    },
    seek: function (clipSeconds) {  // through meshcat's own time control
      viewer.animator.pause();
      if (viewer.animator.time_scrubber) { viewer.animator.time_scrubber.setValue(clipSeconds); }
      else { viewer.animator.seek(clipSeconds); viewer.animator.time = clipSeconds; }
    },
    load: function (bytes) {
      var view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
      var off = 0, text = new TextDecoder("utf-8");
      function u32() { var v = view.getUint32(off, true); off += 4; return v; }
      var nb = u32();
      for (var i = 0; i < nb; i++) {
        var n = u32();
        blobs.push(text.decode(bytes.subarray(off, off + n)));
        off += n;
      }
      var nc = u32();
      for (var k = 0; k < nc; k++) {
        var m = u32();
        viewer.handle_command_bytearray(bytes.slice(off, off + m));
        off += m;
      }
      window.dffsm.ready = true;
      document.body.setAttribute("data-dffsm-ready", "1");
    },
    fail: fail
  };
  window.addEventListener("error", function (e) { fail(e.message); });
  document.addEventListener("keydown", function (e) {
    if (e.code !== "Space" || !viewer.animator) { return; }
    e.preventDefault();
    if (viewer.animator.playing) { viewer.animator.pause(); } else { viewer.animator.play(); }
  });
  requestAnimationFrame(tick);
})();
