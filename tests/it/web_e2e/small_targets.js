// The tap targets of the page in view smaller than 44 × 44 CSS px (WCAG 2.5.5), as
// "tag \"text\" w×h" lines. A link inside running text is exempt, as WCAG allows; a
// checkbox counts with its label; what is not shown is not a target.
const small = [];
const vw = window.innerWidth;
const running = (a) => !!a.closest('p, figcaption, dd, .help, .hint, .count, .error, dl.glossary, .notice, .problems li');
const size = (r) => [r.width, r.height];
const visible = (e) => {
  const r = e.getBoundingClientRect();
  if (r.width === 0 || r.height === 0 || r.right <= 0 || r.left >= vw) return false;
  const s = getComputedStyle(e);
  return s.visibility !== 'hidden' && s.display !== 'none';
};
for (const e of document.querySelectorAll('a[href], button, input:not([type=hidden]), select, textarea, summary')) {
  if (e.tagName === 'A' && running(e)) continue;
  let r = e.getBoundingClientRect();
  let w = r.width, h = r.height;
  if (e.tagName === 'INPUT' && (e.type === 'checkbox' || e.type === 'radio')) {
    const l = e.closest('label') || (e.id && document.querySelector(`label[for="${e.id}"]`));
    if (l && visible(l)) { const lr = l.getBoundingClientRect(); w = Math.max(w, lr.width); h = Math.max(h, lr.height); }
    else if (!visible(e)) continue;
  } else if (!visible(e)) continue;
  if (w < 43.5 || h < 43.5) small.push(`${e.tagName.toLowerCase()}${e.type ? '[' + e.type + ']' : ''} "${(e.textContent || e.getAttribute('aria-label') || e.name || '').trim().slice(0, 40)}" ${Math.round(w)}x${Math.round(h)}`);
}
return small;
