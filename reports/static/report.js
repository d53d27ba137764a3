/* pidkit report pages: render the formulas with the vendored KaTeX; before printing, open every
   collapsed block and load every lazy figure (a printed report hides nothing).

   A formula is an element with data-tex (the LaTeX, from reports/content.py) whose text is the
   same formula in plain text: without JavaScript, without KaTeX (pages with no formula do not
   load it) or where KaTeX cannot parse it, the plain text stays.  The plain text is kept in
   data-text too: printed, a long formula and a formula in a table are shown as that text, which
   wraps (a rendered fraction or matrix cannot, and would push columns off the page).  trust is off (no \href, \url,
   \htmlClass...): the LaTeX comes from the study results. */
(function () {
  "use strict";
  function renderFormulas() {
    if (typeof katex === "undefined") { return; }
    var nodes = document.querySelectorAll("[data-tex]");
    for (var i = 0; i < nodes.length; i++) {
      var el = nodes[i];
      var plain = el.textContent;
      el.setAttribute("data-text", plain);
      try {
        katex.render("\\displaystyle " + el.getAttribute("data-tex"), el, {
          throwOnError: true, displayMode: false, trust: false, strict: "ignore",
          output: "htmlAndMathml"
        });
        el.classList.add("rendered");
      } catch (e) {
        el.textContent = plain;
        el.classList.add("unrendered");
      }
    }
  }
  window.addEventListener("beforeprint", function () {
    var all = document.querySelectorAll("details");
    for (var i = 0; i < all.length; i++) { all[i].open = true; }
    var imgs = document.querySelectorAll("img[loading=lazy]");
    for (var j = 0; j < imgs.length; j++) { imgs[j].loading = "eager"; }
  });
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", renderFormulas);
  } else {
    renderFormulas();
  }
})();
