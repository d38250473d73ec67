(async function () {
  "use strict";
  try {
    var el = document.getElementById("dffsm-payload");
    var raw = atob(el.textContent.trim());
    var bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) { bytes[i] = raw.charCodeAt(i); }
    if (el.getAttribute("data-encoding") === "gzip") {
      if (typeof DecompressionStream === "undefined") {
        dffsm.fail("This browser cannot decompress the scene (no DecompressionStream); " +
                   "open the file in a current Chrome, Firefox or Safari.");
        return;
      }
      var stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
      bytes = new Uint8Array(await new Response(stream).arrayBuffer());
    }
    dffsm.load(bytes);
  } catch (e) {
    dffsm.fail("could not load the scene: " + e);
  }
})();
