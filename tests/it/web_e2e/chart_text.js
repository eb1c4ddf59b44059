// The text of the page's plots as shown, in CSS px. A plot is an <img> of an SVG, whose
// text the page cannot reach: each is fetched, put into the page off-screen at the width
// the <img> is shown, and every <text> measured there (its computed font size times the
// drawing's scale, getScreenCTM). Answers {plots, texts, sizes: [px, "text"] pairs}.
const done = arguments[arguments.length - 1];
const imgs = [...document.querySelectorAll('img')]
  .filter((i) => /\.svg(\?|$)/.test(i.getAttribute('src') || '') && i.getBoundingClientRect().width > 0);
(async () => {
  const sizes = [];
  for (const img of imgs) {
    const text = await (await fetch(img.src, { credentials: 'same-origin' })).text();
    const svg = new DOMParser().parseFromString(text, 'image/svg+xml').documentElement;
    const box = document.createElement('div');
    box.style.position = 'absolute';
    box.style.left = '-10000px';
    box.style.top = '0';
    box.style.width = `${img.clientWidth}px`;
    svg.setAttribute('width', '100%');
    svg.removeAttribute('height');
    box.appendChild(document.importNode(svg, true));
    document.body.appendChild(box);
    for (const t of box.querySelectorAll('text')) {
      const m = t.getScreenCTM();
      const scale = Math.hypot(m.a, m.b);
      sizes.push([parseFloat(getComputedStyle(t).fontSize) * scale, (t.textContent || '').trim().slice(0, 40)]);
    }
    box.remove();
  }
  return { plots: imgs.length, sizes };
})().then(done, (e) => done({ error: String(e) }));
