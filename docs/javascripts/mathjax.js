// MathJax configuration for pymdownx.arithmatex (generic mode). MathJax itself is
// loaded by the reader's browser only if the site is served with it; the pages stay
// readable as plain TeX without it.
window.MathJax = {
  tex: { inlineMath: [["\\(", "\\)"]], displayMath: [["\\[", "\\]"]], processEscapes: true },
  options: { ignoreHtmlClass: ".*|", processHtmlClass: "arithmatex" }
};
