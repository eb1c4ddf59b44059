// horseback: follow jobs live. Every element with data-job="<id>" polls /api/v1/jobs/<id>
// once a second and shows its status; when the job ends, an element with data-reload
// reloads the page, which then shows the result. Without JavaScript the pages refresh
// themselves (a <noscript> meta refresh) or offer a reload link.
(function () {
  "use strict";
  var words = { queued: "Waiting", running: "Processing", done: "Done", failed: "Failed" };
  function poll(el, delay) {
    var id = el.getAttribute("data-job");
    if (!id) { return; }
    fetch("/api/v1/jobs/" + encodeURIComponent(id), { headers: { accept: "application/json" }, credentials: "same-origin" })
      .then(function (r) { if (!r.ok) { throw new Error("status " + r.status); } return r.json(); })
      .then(function (job) {
        var status = el.querySelector("[data-status]");
        if (status) {
          status.textContent = words[job.status] || job.status;
          status.className = "status status-" + job.status;
        }
        var bar = el.querySelector("progress");
        if (bar && typeof job.progress === "number") { bar.value = job.progress; }
        var pct = el.querySelector("[data-pct]");
        if (pct && typeof job.progress === "number") { pct.textContent = Math.round(job.progress * 100) + " %"; }
        if (job.status === "done" || job.status === "failed") {
          if (el.hasAttribute("data-reload")) { window.location.reload(); }
        } else {
          window.setTimeout(function () { poll(el, 1000); }, 1000);
        }
      })
      .catch(function () { window.setTimeout(function () { poll(el, Math.min(delay * 2, 10000)); }, delay); });
  }
  var els = document.querySelectorAll("[data-job]");
  for (var i = 0; i < els.length; i++) { poll(els[i], 1000); }
})();
