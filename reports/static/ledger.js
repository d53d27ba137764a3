/* pidkit ledger page: the claims of ledger-data.js in a Tabulator table (vendored, see
   static/vendor/), with the filters of the form above it kept in the address bar.
   Filtering, sorting and the virtual rendering are Tabulator's; this file only builds the
   cells (as DOM nodes: no data text is ever parsed as HTML) and maps controls and URL to
   Tabulator filters.  Row fields: reports/ledger_page.py, FIELDS. */
(function () {
  "use strict";
  var D = window.PIDKIT_LEDGER;
  function mark(name) { if (window.performance && performance.mark) { performance.mark(name); } }
  mark("ledger-start");
  var FILTERS = [  // URL parameter -> row field
    ["chapter", "ch"], ["status", "st"], ["verdict", "v"], ["basis", "ba"],
    ["artifact", "art"], ["band", "b"]
  ];
  var SEARCHED = ["id", "art", "sd", "g", "q", "p", "r", "c", "v", "ba", "bn", "dg", "n", "set"];
  var target = null;  // anchor of the highlighted row

  function rowsOf(data) {
    var F = data.fields, S = data.strings, out = new Array(data.rows.length);
    for (var i = 0; i < data.rows.length; i++) {
      var r = data.rows[i], o = {};
      for (var j = 0; j < F.length; j++) { o[F[j]] = r[j]; }
      data.strings_fields.forEach(function (f) { o[f] = S[o[f]]; });
      out[i] = o;
    }
    return out;
  }

  /* the text a search looks in, made on the first search */
  var searchable = false;
  function makeSearchable() {
    if (searchable) { return; }
    rows.forEach(function (o) {
      o._hay = SEARCHED.map(function (f) { return o[f]; }).join("\n").toLowerCase();
    });
    searchable = true;
  }

  function el(tag, cls, text) {
    var e = document.createElement(tag);
    if (cls) { e.className = cls; }
    if (text !== undefined && text !== null) { e.textContent = text; }
    return e;
  }
  function add(parent) {
    for (var i = 1; i < arguments.length; i++) {
      var c = arguments[i];
      if (c === null || c === undefined || c === "") { continue; }
      parent.appendChild(typeof c === "string" ? document.createTextNode(c) : c);
    }
    return parent;
  }
  function small(text, cls) { return text ? el("small", cls || "", text) : null; }
  function link(cls, text, href, title) {  // a link where there is a target, else plain text
    var e = el(href ? "a" : "span", cls, text);
    if (href) { e.href = href; }
    if (title) { e.title = title; }
    return e;
  }
  /* a status badge linking to its glossary entry on the index (reports/anchors.py) */
  function badge(cls, text, status) {
    return link("badge " + cls, text, D.glossary.status[status], "what " + status + " means");
  }

  /* long text: clamped to a few lines, a button opens it (and re-measures the row) */
  function clamped(cell, parts, long) {
    var box = el("div", long ? "clamp" : "");
    parts.forEach(function (p) { if (p) { add(box, p); } });
    if (!long) { return box; }
    var wrap = el("div");
    var more = el("button", "more", "more");
    more.type = "button";
    more.addEventListener("click", function (ev) {
      ev.stopPropagation();
      var open = box.classList.toggle("open");
      more.textContent = open ? "less" : "more";
      cell.getRow().normalizeHeight();
    });
    return add(wrap, box, more);
  }

  var fmt = {
    claim: function (cell) {
      var d = cell.getData(), box = el("div");
      var link = el("a", "permalink", "#");
      link.href = "#" + d.a;
      link.title = "link to this claim";
      link.setAttribute("aria-label", "link to claim " + d.id);
      add(box, el("code", "", d.id), " ", link);
      if (d.sd) { add(box, el("br"), small(d.sd + (d.q ? " · " + d.q : ""), "note")); }
      return box;
    },
    artifact: function (cell) {  // linked to where its chapter page shows the claim
      var d = cell.getData(), box = el("div");
      var where = (D.chapters[d.ch] || "its chapter") + ": " + d.wl;
      add(box, link("back", d.art, d.w, d.w ? "shown on " + where : ""));
      if (d.w && d.wl !== d.art) { add(box, el("br"), small("in " + d.wl, "note")); }
      return box;
    },
    chapter: function (cell) {  // "ch5" -> "5", titled "Chapter 5"
      var s = el("span", "", String(cell.getValue()).replace(/^ch/, ""));
      s.title = D.chapters[cell.getValue()] || cell.getValue();
      return s;
    },
    printed: function (cell) {
      var d = cell.getData();
      return add(el("span", "num"), el("span", "nowrap", d.p), d.sc ? " " : "", small(d.sc));
    },
    regenerated: function (cell) {
      var d = cell.getData(), box = add(el("span", "num"), el("span", "nowrap", d.r));
      if (d.rf && d.rf !== d.r) { box.title = "as computed: " + d.rf; }
      if (d.c) { add(box, el("br"), small("corrected " + d.c, "corr")); }
      return box;
    },
    difference: function (cell) {
      var d = cell.getData();
      var s = el("span", "diff band-" + d.b, d.d || "—");  // style.css's bands
      s.title = bandLabel(d.b);
      return s;
    },
    verdict: function (cell) {
      var d = cell.getData(), box = el("div");
      add(box, badge(D.verdict_classes[d.v] || "", d.v, d.st));
      if (d.gs !== d.st) {
        add(box, el("br"), small("group " + d.g + ": ", "note"), badge("st-" + d.gs, d.gs, d.gs));
      }
      return box;
    },
    basis: function (cell) {
      var d = cell.getData();
      var word = link("basis", d.ba, D.glossary.basis[d.ba], "what the basis " + d.ba + " means");
      return clamped(cell, [word, d.bn ? el("br") : null, small(d.bn, "note")], d.bn.length > 90);
    },
    diagnosis: function (cell) {
      var d = cell.getData();
      var parts = [d.dg];
      if (d.n) { parts.push(d.dg ? el("br") : null, small(d.n, "note")); }
      if (d.tr) { parts.push(el("br"), small("tolerance: " + d.tr, "note")); }
      var len = d.dg.length + d.n.length + d.tr.length;
      return clamped(cell, parts, len > 260);
    },
    settings: function (cell) {  // the names, one link to the study's settings below
      var d = cell.getData();
      if (!d.set) { return ""; }
      var a = el("a", "setting", d.set);
      a.href = "#" + D.settings_anchors[d.sd];
      a.title = "settings of study " + d.sd;
      return a;
    }
  };

  function bandLabel(b) {
    var o = document.querySelector('#band-filter option[value="' + b + '"]');
    return o ? o.textContent.replace(/\s*\(\d+\)$/, "") : b;
  }

  /* numbers first in order, then rows without one, whatever the direction */
  function numeric(field) {
    return function (a, b, aRow, bRow, column, dir) {
      var x = aRow.getData()[field], y = bRow.getData()[field];
      if (x === null && y === null) { return 0; }
      if (x === null) { return dir === "asc" ? 1 : -1; }
      if (y === null) { return dir === "asc" ? -1 : 1; }
      return x - y;
    };
  }

  /* widths: a minimum and a share of the rest (fitColumns), so that a 1400 px window shows every
     column and a narrower one scrolls the table sideways */
  var columns = [
    {title: "Claim", field: "id", formatter: fmt.claim, sorter: "alphanum", minWidth: 170,
     widthGrow: 2, cssClass: "wrap"},
    {title: "Ch", field: "ch", formatter: fmt.chapter, sorter: "alphanum", width: 50},
    {title: "Artifact", field: "art", formatter: fmt.artifact, sorter: "alphanum", minWidth: 84,
     widthGrow: 0.9, cssClass: "wrap"},
    {title: "Printed", field: "pv", formatter: fmt.printed, sorter: numeric("pv"), minWidth: 96,
     widthGrow: 1, hozAlign: "right", cssClass: "wrap"},
    {title: "Regenerated", field: "rv", formatter: fmt.regenerated, sorter: numeric("rv"),
     minWidth: 110, widthGrow: 1.1, hozAlign: "right", cssClass: "wrap"},
    {title: "Tolerance", field: "tol", minWidth: 88, widthGrow: 0.8, hozAlign: "right",
     headerSort: false},
    {title: "Difference", field: "dk", formatter: fmt.difference, sorter: numeric("dk"),
     minWidth: 104, widthGrow: 1, cssClass: "wrap"},
    {title: "Verdict", field: "v", formatter: fmt.verdict, minWidth: 130, widthGrow: 1.5,
     cssClass: "wrap"},
    {title: "Basis", field: "ba", formatter: fmt.basis, minWidth: 90, widthGrow: 1,
     cssClass: "wrap"},
    {title: "Diagnosis · note", field: "dg", formatter: fmt.diagnosis, minWidth: 220,
     widthGrow: 4, headerSort: false, cssClass: "wrap"},
    {title: "Settings", field: "set", formatter: fmt.settings, minWidth: 100, widthGrow: 1.1,
     headerSort: false, cssClass: "wrap"}
  ];


  var form = document.getElementById("ledger-filters");
  var search = document.getElementById("search");
  var counter = document.getElementById("ledger-count");

  function control(name) { return document.getElementById(name + "-filter"); }

  function fromUrl() {
    var q = new URLSearchParams(window.location.search);
    FILTERS.forEach(function (f) {
      var c = control(f[0]), v = q.get(f[0]) || "";
      if (v && !c.querySelector('option[value="' + CSS.escape(v) + '"]')) {
        var o = el("option", "", v + " (0)");  // a value this build does not have: kept, shown
        o.value = v;
        c.appendChild(o);
      }
      c.value = v;
    });
    search.value = q.get("q") || "";
  }

  function filterList() {
    var list = [];
    FILTERS.forEach(function (f) {
      var v = control(f[0]).value;
      if (v) { list.push({field: f[1], type: "=", value: v}); }
    });
    var words = search.value.trim();
    if (words) {
      makeSearchable();
      list.push({field: "_hay", type: "keywords", value: words.toLowerCase().replace(/\s+/g, " "),
                 params: {matchAll: true, separator: " "}});
    }
    return list;
  }

  function toUrl() {
    var q = new URLSearchParams();
    FILTERS.forEach(function (f) {
      var v = control(f[0]).value;
      if (v) { q.set(f[0], v); }
    });
    if (search.value.trim()) { q.set("q", search.value.trim()); }
    var s = q.toString();
    var url = window.location.pathname + (s ? "?" + s : "") + window.location.hash;
    try { window.history.replaceState(null, "", url); } catch (e) { /* a browser that refuses */ }
  }

  fromUrl();
  var rows = rowsOf(D);
  mark("ledger-rows");
  var table = new Tabulator("#ledger-table", {
    data: rows,
    index: "a",
    columns: columns,
    height: "max(420px, calc(100vh - 5rem))",
    layout: "fitColumns",
    renderVertical: "virtual",
    renderVerticalBuffer: 300,  // px drawn beyond the view (default: a whole view each way)
    initialFilter: filterList(),
    placeholder: "No claim matches the filters.",
    columnDefaults: {vertAlign: "top", headerSortTristate: true, headerWordWrap: true},
    printAsHtml: true,
    printRowRange: "active",
    rowFormatter: function (row) {
      var e = row.getElement();
      e.id = row.getData().a;
      e.classList.toggle("is-target", row.getData().a === target);
    }
  });

  function showCount(n) {
    counter.textContent = n === rows.length ? rows.length + " claims"
      : n + " of " + rows.length + " claims match";
  }

  function apply() {
    table.setFilter(filterList());
    toUrl();
  }

  var typing = null;
  search.addEventListener("input", function () {
    clearTimeout(typing);
    typing = setTimeout(apply, 150);
  });
  FILTERS.forEach(function (f) { control(f[0]).addEventListener("change", apply); });
  form.addEventListener("submit", function (ev) { ev.preventDefault(); apply(); });
  form.addEventListener("reset", function () { setTimeout(apply, 0); });

  function openSettings(id) {
    var d = document.getElementById(id);
    if (d && d.tagName === "DETAILS") { d.open = true; d.scrollIntoView(); }
  }

  function goTo(anchor) {
    var row = table.getRow(anchor);
    if (!row) {
      counter.textContent = "No claim has the anchor #" + anchor + " in this report.";
      return;
    }
    if (row.getPosition() === false) {  // hidden by a filter: show every claim
      FILTERS.forEach(function (f) { control(f[0]).value = ""; });
      search.value = "";
      table.clearFilter();
      toUrl();
    }
    var old = target ? table.getRow(target) : null;
    target = anchor;
    if (old) { old.reformat(); }
    row.reformat();
    // to the top of the view, then back up by a real scroll until the row is a third of the
    // way down, which the virtual renderer answers by drawing the rows above (its "center" can
    // leave a gap there)
    table.scrollToRow(row, "top", true).then(function () {
      var holder = document.querySelector("#ledger-table .tabulator-tableholder");
      var e = row.getElement();
      var off = e.getBoundingClientRect().top - holder.getBoundingClientRect().top;
      var want = holder.clientHeight / 3;
      if (off < want) { holder.scrollTop = Math.max(0, holder.scrollTop - (want - off)); }
      document.getElementById("ledger-table").scrollIntoView({block: "start"});
      e.classList.add("is-target");
      if (e.focus) { e.setAttribute("tabindex", "-1"); e.focus({preventScroll: true}); }
      document.body.setAttribute("data-ledger-target", anchor);
    });
  }

  function onHash() {
    var h = decodeURIComponent(window.location.hash.slice(1));
    if (!h) { return; }
    if (h.indexOf("claim-") === 0) { goTo(h); } else { openSettings(h); }
  }

  table.on("dataFiltered", function (filters, shown) { showCount(shown.length); });
  table.on("tableBuilt", function () {
    showCount(table.getDataCount("active"));
    // the browser scrolls to a fragment's element until the page has loaded: go to the claim
    // after that, so that its row ends up in the middle of the table with the header in view
    if (document.readyState === "complete") { onHash(); }
    else { window.addEventListener("load", function () { setTimeout(onHash, 0); }); }
    document.body.setAttribute("data-ledger-ready", "1");
    mark("ledger-ready");
  });
  window.addEventListener("hashchange", onHash);
})();
