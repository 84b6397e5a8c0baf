// MathJax configuration for pymdownx.arithmatex (generic mode); MathJax itself comes
// after it in extra_javascript. Offline, the pages stay readable as plain TeX.
window.MathJax = {
  tex: { inlineMath: [["\\(", "\\)"]], displayMath: [["\\[", "\\]"]], processEscapes: true },
  options: { ignoreHtmlClass: ".*|", processHtmlClass: "arithmatex" }
};
