"""The behaviour tree as a self-contained SVG (no Graphviz needed): a tidy
layered layout, leaves left to right in tick order, each parent centred
over its children, shapes and colours after py_trees' dot export."""

from __future__ import annotations

from html import escape

import py_trees

#: node kind -> (fill, symbol before the name)
STYLE = {
    "sequence": ("#ffb86c", "→"),
    "selector": ("#8be9fd", "?"),
    "parallel": ("#f1fa8c", "⇉"),
    "decorator": ("#f8f8ff", "◇"),
    "behaviour": ("#e5e5e5", ""),
}
NODE_H, ROW_H, GAP = 26, 64, 10
CHAR_W = 6.6  # px per character at the 11 px font


def _kind(node: py_trees.behaviour.Behaviour) -> str:
    if isinstance(node, py_trees.composites.Sequence):
        return "sequence"
    if isinstance(node, py_trees.composites.Selector):
        return "selector"
    if isinstance(node, py_trees.composites.Parallel):
        return "parallel"
    if isinstance(node, py_trees.decorators.Decorator):
        return "decorator"
    return "behaviour"


def tree_svg(root: py_trees.behaviour.Behaviour) -> str:
    placed: list[tuple[py_trees.behaviour.Behaviour, float, int, float]] = []  # node, centre x, depth, width
    edges: list[tuple[int, int]] = []
    cursor = [0.0]

    def place(node: py_trees.behaviour.Behaviour, depth: int) -> int:
        label = f"{STYLE[_kind(node)][1]} {node.name}".strip()
        width = len(label) * CHAR_W + 16
        index = len(placed)
        placed.append((node, 0.0, depth, width))
        start = cursor[0]
        children = [place(c, depth + 1) for c in node.children]
        if children:
            centre = (placed[children[0]][1] + placed[children[-1]][1]) / 2
            if centre - width / 2 < start:  # a parent wider than its children's span: the subtree moves right
                delta = start - (centre - width / 2)
                for i in range(index + 1, len(placed)):
                    n, x, d, w = placed[i]
                    placed[i] = (n, x + delta, d, w)
                centre += delta
                cursor[0] += delta
            cursor[0] = max(cursor[0], centre + width / 2 + GAP)
        else:
            centre = cursor[0] + width / 2
            cursor[0] += width + GAP
        placed[index] = (node, centre, depth, width)
        edges.extend((index, c) for c in children)
        return index

    place(root, 0)
    shift = -min(x - w / 2 for _, x, _, w in placed) + GAP
    width = max(x + w / 2 for _, x, _, w in placed) + shift + GAP
    height = (max(d for _, _, d, _ in placed) + 1) * ROW_H
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width:.0f} {height:.0f}" '
           f'width="{width:.0f}" height="{height:.0f}" font-family="sans-serif" font-size="11">']
    for a, b in edges:
        (_, xa, da, _), (_, xb, db, _) = placed[a], placed[b]
        out.append(f'<line x1="{xa + shift:.1f}" y1="{da * ROW_H + 12 + NODE_H:.1f}" x2="{xb + shift:.1f}" '
                   f'y2="{db * ROW_H + 12:.1f}" stroke="#888"/>')
    for node, x, d, w in placed:
        fill, symbol = STYLE[_kind(node)]
        label = escape(f"{symbol} {node.name}".strip())
        rx = 2 if _kind(node) == "behaviour" else 8
        out.append(f'<g><title>{escape(type(node).__name__)}</title>'
                   f'<rect x="{x + shift - w / 2:.1f}" y="{d * ROW_H + 12}" width="{w:.1f}" height="{NODE_H}" '
                   f'rx="{rx}" fill="{fill}" stroke="#555"/>'
                   f'<text x="{x + shift:.1f}" y="{d * ROW_H + 12 + NODE_H / 2 + 4:.1f}" '
                   f'text-anchor="middle">{label}</text></g>')
    out.append("</svg>")
    return "\n".join(out)
