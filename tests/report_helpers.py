"""Parsing the report pages in tests: tag balance, execution sections, metrics, image sources."""

from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path


class Page(HTMLParser):
    """Collects what the tests look at, and checks that every tag is closed in order."""

    VOID = {"img", "input", "br", "meta", "hr", "link", "source", "wbr"}
    SVG_VOID_OK = {"circle", "line", "rect", "polyline", "polygon", "path", "image"}

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.sections: list[dict] = []
        self.srcs: list[str] = []
        self.hrefs: list[str] = []
        self.scripts_src: list[str] = []
        self._metric: tuple[dict, str] | None = None
        self._row: dict | None = None
        self._text: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section" and "execution" in (a.get("class") or ""):
            self.sections.append({"id": a.get("id"), "index": a.get("data-index"), "metrics": {},
                                  "nodes": [], "dl": {}, "hidden": "hidden" in a})
        if tag in ("img", "image"):
            self.srcs.append(a.get("src") or a.get("xlink:href") or "")
        if "href" in a:
            self.hrefs.append(a["href"])
        if tag == "script" and a.get("src"):
            self.scripts_src.append(a["src"])
        sec = self.sections[-1] if self.sections and "section" in self.stack + [tag] else None
        if tag == "td" and sec is not None and ("data-metric" in a or "data-dl" in a):
            self._metric = (sec, a.get("data-metric") or f"dl:{a['data-dl']}")
            self._text = []
        if tag == "b" and sec is not None and a.get("data-metric"):
            self._metric = (sec, a["data-metric"])
            self._text = []
        if tag == "tr" and sec is not None and "data-node" in a:
            self._row = {"node": int(a["data-node"]), "open": "open" in (a.get("class") or ""), "cells": []}
        if tag == "td" and self._row is not None:
            self._text = []
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag not in self.VOID:
            self.stack.pop()

    def handle_endtag(self, tag):
        if tag in self.VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.stack[-1] if self.stack else None}>")
            if tag in self.stack:
                while self.stack and self.stack.pop() != tag:
                    pass
            return
        self.stack.pop()
        if tag in ("td", "b") and self._metric is not None:
            sec, key = self._metric
            if key.startswith("dl:"):
                sec["dl"][int(key[3:])] = "".join(self._text).strip()
            else:
                sec["metrics"][key] = "".join(self._text).strip()
            self._metric = None
        elif tag == "td" and self._row is not None:
            self._row["cells"].append("".join(self._text).strip())
        elif tag == "tr" and self._row is not None:
            self.sections[-1]["nodes"].append(self._row)
            self._row = None

    def handle_data(self, data):
        self._text.append(data)


def parse(path: Path) -> Page:
    p = Page()
    p.feed(path.read_text(encoding="utf-8"))
    p.close()
    assert not p.errors, p.errors[:5]
    assert not p.stack, f"unclosed tags: {p.stack}"
    return p
