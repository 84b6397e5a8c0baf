// MathJax configuration for pymdownx.arithmatex (generic mode); MathJax itself comes after
// it in extra_javascript, served from the site (hooks/offline_mathjax.py), so no network.
window.MathJax = {
  tex: { inlineMath: [["\\(", "\\)"]], displayMath: [["\\[", "\\]"]], processEscapes: true },
  options: { ignoreHtmlClass: ".*|", processHtmlClass: "arithmatex" }
};
