// The linearized model as the page shows it: A, B, C, D, the poles and the transfer
// functions, typeset (MathML elements) and as plain text.
import { display, fromServer, matrix, mi, mn, mo, mtext, m, symbol } from "./math.js";

const pole = ([re, im]) => (im
  ? m("mrow", mn(re), mo(im < 0 ? "-" : "+"), mn(Math.abs(im)), mi("j")) : mn(re));

// [what, <math> element] for each formula of the panel.
export function linearMath(out) {
  const items = [];
  const names = (list) => matrix(list.map((name) => [symbol(name)]));
  if (out.states.length) items.push(["x", display(mi("x"), mo("="), names(out.states))]);
  for (const key of ["A", "B", "C", "D"]) {
    items.push([key, display(mi(key), mo("="), matrix(out[key].map((row) => row.map(mn))))]);
  }
  const poles = out.poles.flatMap((p, k) => (k ? [mo(","), pole(p)] : [pole(p)]));
  items.push(["poles", out.poles.length ? display(mtext("poles: "), ...poles)
    : display(mtext("no poles"))]);
  for (const [pair, tf] of Object.entries(out.transfer)) {
    const [y, u] = pair.split("/");
    const ratio = m("mfrac", m("mrow", symbol(y), mo("("), mi("s"), mo(")")),
      m("mrow", symbol(u), mo("("), mi("s"), mo(")")));
    const value = fromServer(tf.mathml);
    items.push([`G ${pair}`, display(ratio, mo("="), ...value.childNodes)]);
  }
  return items;
}

export function linearText(out) {
  const rows = (m) => m.map((r) => r.map((v) => v.toPrecision(4)).join("  ")).join("\n");
  const poles = out.poles.map(([re, im]) => (im ? `${re.toPrecision(4)} ${im < 0 ? "-" : "+"} ${Math.abs(im).toPrecision(4)}j` : re.toPrecision(4)));
  const tfs = Object.entries(out.transfer).map(([k, v]) => `${k} = ${v.text}`).join("\n");
  return `x = [${out.states}]  u = [${out.inputs}]  y = [${out.outputs}]\nA =\n${rows(out.A)}\nB =\n${rows(out.B)}\nC =\n${rows(out.C)}\nD =\n${rows(out.D)}\npoles: ${poles.join(", ")}` +
    (tfs ? `\ntransfer functions:\n${tfs}` : "\n(declare outputs for transfer functions)");
}
