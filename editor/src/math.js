// Typeset mathematics without a library: the browser lays out MathML itself. The server sends
// the model's equations as presentation MathML (sympy's printer); the page builds the
// linearized model's matrices as MathML elements here.
const NS = "http://www.w3.org/1998/Math/MathML";
const TAGS = new Set(["math", "mrow", "mi", "mn", "mo", "mtext", "mspace", "msub", "msup",
  "msubsup", "mfrac", "msqrt", "mroot", "mover", "munder", "munderover", "mtable", "mtr", "mtd",
  "mfenced", "mstyle", "mpadded", "mphantom", "semantics", "annotation"]);
const ATTRIBUTES = new Set(["xmlns", "display", "accent", "columnalign", "width", "mathvariant",
  "stretchy", "fence", "separator", "open", "close", "separators", "lspace", "rspace",
  "displaystyle"]);

// One element, its children elements or text.
export function m(tag, ...children) {
  const node = document.createElementNS(NS, tag);
  for (const child of children) node.append(child);
  return node;
}

// A copy of server MathML in this document's MathML namespace, keeping only MathML elements
// and presentational attributes (names in a model are identifiers, but nothing else passes).
function copy(source) {
  if (source.nodeType === Node.TEXT_NODE) return document.createTextNode(source.textContent);
  const tag = source.localName;
  if (source.nodeType !== Node.ELEMENT_NODE || !TAGS.has(tag)) return null;
  const node = document.createElementNS(NS, tag);
  for (const { name, value } of source.attributes) {
    if (ATTRIBUTES.has(name) && name !== "xmlns") node.setAttribute(name, value);
  }
  for (const child of source.childNodes) {
    const kept = copy(child);
    if (kept) node.append(kept);
  }
  return node;
}

// The <math> element of a MathML text from the server, or a text node when it has none.
export function fromServer(text) {
  const parsed = new DOMParser().parseFromString(text, "text/html");
  const math = parsed.body.querySelector("math");
  return math ? copy(math) : document.createTextNode(text);
}

// A displayed formula: <math display="block"> around the given children.
export function display(...children) {
  const node = m("math", ...children);
  node.setAttribute("display", "block");
  return node;
}

export const mi = (text) => m("mi", text);
export const mo = (text) => m("mo", text);
export const mtext = (text) => m("mtext", text);

// A number to 4 significant digits, powers of ten written out.
export function mn(value) {
  if (value === 0) return m("mn", "0");
  const text = Number(value.toPrecision(4)).toString();
  const [mantissa, exponent] = text.split(/e\+?/);
  if (exponent === undefined) return m("mn", text);
  return m("mrow", m("mn", mantissa), mo("\u00b7"), m("msup", m("mn", "10"), m("mn", exponent)));
}

// A name such as p_L1 as a subscripted identifier.
export function symbol(name) {
  const [base, ...rest] = name.split("_");
  return rest.length ? m("msub", mi(base), mi(rest.join("_"))) : mi(name);
}

// A bracketed matrix of the given cells (rows of elements).
export function matrix(rows) {
  if (!rows.length || !rows[0].length) return m("mrow", mo("["), mo("]"));
  const table = m("mtable", ...rows.map((r) => m("mtr", ...r.map((cell) => m("mtd", cell)))));
  return m("mrow", mo("["), table, mo("]"));
}
