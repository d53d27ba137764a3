/* pidkit build --pdf (reports/pdf.py): the report's pages as one printable document.
   Run by Playwright in the first page (index.html): `book(args)` appends the <main> of one
   report page (its HTML as the page itself made it, formulas already rendered by KaTeX) as a
   <section class="pdf-page">.  Ids get the page's name in front ("ch5--table-5.6"), so that the
   pages' ids cannot collide, and every link to a page of the PDF ("ch5.html#table-5.6",
   "#legend", "index.html#status-reproduced") becomes a link inside the document (Chromium makes
   it a link of the PDF); a link to a file the PDF does not hold (the ledger, CSV, SVG) loses its
   target and stays as text, so that the PDF does not depend on where the report folder is.
   Nothing here parses data text as HTML: `html` is the report's own markup (autoescaped by the
   templates). */
(function () {
  "use strict";
  function stem(page) { return page.replace(/\.html$/, ""); }

  function target(href, page, pages) {
    if (/^[a-z][a-z0-9+.-]*:/i.test(href)) { return null; }  // another scheme: none here
    var m = href.match(/^([^#?]*)(\?[^#]*)?(?:#(.*))?$/);
    if (!m) { return null; }
    var file = m[1] || page;
    if (m[2] || pages.indexOf(file) < 0) { return null; }  // a file the PDF does not hold
    var frag = m[3] || "";
    try { frag = decodeURIComponent(frag); } catch (e) { /* keep it as written */ }
    return "#" + (frag ? stem(file) + "--" + frag : "pdf-" + stem(file));
  }

  window.pidkitBook = function (args) {
    var main = document.querySelector("main");
    if (args.first) {  // the shell: index.html without its own content, contents or site bar
      var thesis = document.querySelector(".thesis-title");
      document.title = args.title + (thesis ? ": " + thesis.textContent.trim() : "");
      main.textContent = "";
      ["nav.site", "nav.toc", ".skip"].forEach(function (sel) {
        document.querySelectorAll(sel).forEach(function (e) { e.remove(); });
      });
      document.querySelectorAll(".page").forEach(function (e) { e.classList.remove("with-toc"); });
      var css = document.createElement("style");
      css.textContent = "section.pdf-page + section.pdf-page { break-before: page; }";
      document.head.appendChild(css);
    }
    (args.css || []).forEach(function (href) {  // the style sheets of the page (KaTeX's)
      var have = Array.prototype.some.call(document.querySelectorAll("link[rel=stylesheet]"),
        function (l) { return l.getAttribute("href") === href; });
      if (!have) {
        var l = document.createElement("link");
        l.rel = "stylesheet";
        l.href = href;
        document.head.appendChild(l);
      }
    });
    var sec = document.createElement("section");
    sec.className = "pdf-page";
    sec.id = "pdf-" + stem(args.page);
    sec.innerHTML = args.html;
    var prefix = stem(args.page) + "--";
    sec.querySelectorAll("[id]").forEach(function (e) { e.id = prefix + e.id; });
    sec.querySelectorAll("a[href]").forEach(function (a) {
      var t = target(a.getAttribute("href"), args.page, args.pages);
      if (t === null) { a.removeAttribute("href"); } else { a.setAttribute("href", t); }
    });
    sec.querySelectorAll("details").forEach(function (d) { d.open = true; });
    sec.querySelectorAll("img[loading]").forEach(function (i) { i.loading = "eager"; });
    main.appendChild(sec);
    return sec.querySelectorAll("[id]").length;
  };
})();
