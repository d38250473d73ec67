try { viewer.connect(); } catch (e) { dffsm.fail("not connected to the meshcat server: " + e); }
window.dffsm.ready = true;
