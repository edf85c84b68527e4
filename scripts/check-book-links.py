#!/usr/bin/env python3
"""Checks the links of the book (docs/ as an mdBook) and of README.md.

    python3 scripts/check-book-links.py [BOOK_DIR]

BOOK_DIR is what `mdbook build` wrote (by default book.toml's build-dir,
target/book). Run it after the build; it reads the built HTML and the
markdown sources, changes nothing, and needs Python 3.11's standard
library only.

- In the built HTML, every relative link (href and src: pages, anchors,
  images, the files docs/ holds) must name a file of the book, and an
  anchor must be an id on the page it names. print.html, every chapter
  again on one page, is not read twice.
- In the markdown, a relative link that leaves the book (into the
  repository's source, e.g. ../learner/src/trainer.rs) must name a file of
  the repository, resolved from the markdown file as GitHub resolves it.
  README.md, which is not in the book, is checked the same way; its
  anchors into the book's pages are checked against the built pages' ids,
  anchors into other markdown against that file's headings.
- Every markdown page under docs/ must be listed in docs/SUMMARY.md (a page
  left out is not in the book, and links to it are dead there).

Links with a scheme (https:, mailto:) are not fetched. Each broken link is
printed as `file: link (reason)` and the exit status is 1; when every link
is fine it prints how many were checked.
"""

import html.parser
import os
import re
import sys
import tomllib
import urllib.parse

ROOT = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
# Markdown files outside the book whose links are checked too.
EXTRA_MARKDOWN = ["README.md"]


def rel(path):
    return os.path.relpath(path, ROOT)


def has_scheme(link):
    return link.startswith("//") or re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:", link) is not None


def split_link(link):
    """(path, fragment), both percent-decoded; a query is dropped."""
    path, _, fragment = link.partition("#")
    path = path.partition("?")[0]
    return urllib.parse.unquote(path), urllib.parse.unquote(fragment)


# --- the built HTML ------------------------------------------------------------


class Page(html.parser.HTMLParser):
    """The ids on an HTML page, its <base>, and its links (line, link)."""

    LINK_ATTRS = {"a": "href", "link": "href", "area": "href", "img": "src",
                  "script": "src", "iframe": "src", "source": "src"}

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids = set()
        self.links = []
        self.base = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        if tag == "a" and attrs.get("name"):
            self.ids.add(attrs["name"])
        if tag == "base" and attrs.get("href") is not None:
            self.base = attrs["href"]
        attr = self.LINK_ATTRS.get(tag)
        if attr and attrs.get(attr) is not None:
            self.links.append((self.getpos()[0], attrs[attr]))

    handle_startendtag = handle_starttag


def parse_page(path, cache={}):
    if path not in cache:
        page = Page()
        with open(path, encoding="utf-8") as f:
            page.feed(f.read())
        page.close()
        cache[path] = page
    return cache[path]


def html_of(chapter):
    """The page mdbook writes for a chapter (a path under src)."""
    stem, _ = os.path.splitext(chapter)
    if os.path.basename(stem) == "README":
        stem = os.path.join(os.path.dirname(stem), "index")
    return stem + ".html"


def check_book(book, src, sources, report):
    """Every relative link of every page of the built book. `sources` maps a
    page (relative to the book) to the markdown it came from, for the
    messages. Returns (links checked, of which with an anchor)."""
    checked = anchors = 0
    book_root = os.path.realpath(book)
    for dirpath, _, files in os.walk(book):
        for name in sorted(files):
            if not name.endswith(".html"):
                continue
            if dirpath == book and name == "print.html":
                # Every chapter again on one page, with the chapters' own
                # links: checked there, not twice.
                continue
            page_path = os.path.join(dirpath, name)
            page_rel = os.path.relpath(page_path, book)
            who = sources.get(page_rel, rel(page_path))
            page = parse_page(page_path)
            if page.base is not None and page.base.startswith("/"):
                # 404.html: mdbook's <base href="/">, the book served at the
                # site's root (book.toml sets no site-url).
                base_dir = os.path.join(book_root, page.base.lstrip("/"))
            else:
                base_dir = os.path.dirname(os.path.realpath(page_path))
            for _, link in page.links:
                if not link or has_scheme(link):
                    continue
                path, fragment = split_link(link)
                if path.startswith("/"):
                    target = os.path.join(book_root, path.lstrip("/"))
                elif path:
                    target = os.path.join(base_dir, path)
                else:
                    target = os.path.realpath(page_path)
                target = os.path.normpath(target)
                if os.path.relpath(target, book_root).startswith(".."):
                    # Out of the book, into the repository: the markdown
                    # pass checks it against the repository.
                    continue
                checked += 1
                if os.path.isdir(target):
                    target = os.path.join(target, "index.html")
                if not os.path.isfile(target):
                    what = "page" if target.endswith(".html") else "file"
                    report(who, link, f"no such {what} in the book: {os.path.relpath(target, book_root)}")
                    continue
                if fragment and target.endswith(".html"):
                    anchors += 1
                    if fragment not in parse_page(target).ids:
                        report(who, link, f"no id '{fragment}' on {os.path.relpath(target, book_root)}")
    return checked, anchors


# --- the markdown --------------------------------------------------------------

FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})")
CODE_SPAN = re.compile(r"(`+)(?:.|\n)*?(?<!`)\1(?!`)")
# [text](target) and ![alt](target); the target may be <...> and carry a title.
INLINE = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*(<[^>]*>|[^\s()]*(?:\([^\s()]*\)[^\s()]*)*)(?:\s+(?:\"[^\"]*\"|'[^']*'|\([^)]*\)))?\s*\)")
REFERENCE = re.compile(r"^ {0,3}\[[^\]]+\]:\s*(<[^>]*>|\S+)", re.M)
RAW_HTML = re.compile(r"<(?:a|img)\b[^>]*?\s(?:href|src)\s*=\s*(\"[^\"]*\"|'[^']*')", re.I)
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")


def prose(text):
    """The markdown with fenced code blocks, inline code and HTML comments
    blanked (newlines kept, so line numbers hold)."""
    out, fence = [], None
    for line in text.split("\n"):
        m = FENCE.match(line)
        if fence:
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence):
                fence = None
            out.append("")
            continue
        if m:
            fence = m.group(1)
            out.append("")
            continue
        out.append(line)
    text = "\n".join(out)
    blank = lambda m: re.sub(r"[^\n]", " ", m.group(0))
    text = re.sub(r"<!--(?:.|\n)*?-->", blank, text)
    return CODE_SPAN.sub(blank, text)


def markdown_links(path):
    with open(path, encoding="utf-8") as f:
        text = prose(f.read())
    links = []
    for regex in (INLINE, REFERENCE, RAW_HTML):
        for m in regex.finditer(text):
            link = m.group(1)
            if link[:1] in "<\"'" and link[-1:] in ">\"'":
                link = link[1:-1]
            links.append((text.count("\n", 0, m.start()) + 1, link.strip()))
    return sorted(links)


def github_slugs(path, cache={}):
    """The anchors GitHub gives a markdown file's headings."""
    if path not in cache:
        slugs, seen = set(), {}
        with open(path, encoding="utf-8") as f:
            for line in prose(f.read()).split("\n"):
                m = HEADING.match(line)
                if not m:
                    continue
                title = re.sub(r"<[^>]+>", "", m.group(2))
                title = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", title)
                slug = re.sub(r"[^\w\- ]", "", title.lower()).replace(" ", "-")
                n = seen.get(slug, 0)
                seen[slug] = n + 1
                slugs.add(slug if n == 0 else f"{slug}-{n}")
        cache[path] = slugs
    return cache[path]


def check_markdown(md, src, book, in_book, report):
    """The relative links of one markdown file that the HTML pass does not
    see: for a book page, those that leave the book; for README.md, all.
    Returns the number checked."""
    checked = 0
    md_dir = os.path.dirname(md)
    for _, link in markdown_links(md):
        if not link or has_scheme(link):
            continue
        path, fragment = split_link(link)
        if not path:
            if in_book:
                continue  # an anchor on the same page: the HTML pass has it
            target = md
        elif path.startswith("/"):
            target = os.path.join(ROOT, path.lstrip("/"))
        else:
            target = os.path.join(md_dir, path)
        target = os.path.normpath(target)
        inside_src = not os.path.relpath(target, src).startswith("..")
        if in_book and inside_src:
            continue  # a page or file of the book: the HTML pass has it
        checked += 1
        if os.path.relpath(target, ROOT).startswith(".."):
            report(rel(md), link, "points outside the repository")
            continue
        if not os.path.exists(target):
            report(rel(md), link, f"no such file in the repository: {rel(target)}")
            continue
        if not fragment or not target.endswith(".md") or os.path.isdir(target):
            continue  # GitHub's line anchors (#L10) on source are not checked
        if inside_src:
            page = os.path.join(book, html_of(os.path.relpath(target, src)))
            if not os.path.isfile(page):
                report(rel(md), link, f"{rel(target)} is not a page of the book (not in SUMMARY.md?)")
            elif fragment not in parse_page(page).ids:
                report(rel(md), link, f"no id '{fragment}' on the book's {os.path.relpath(page, book)}")
        elif fragment not in github_slugs(target):
            report(rel(md), link, f"no heading '{fragment}' in {rel(target)}")
    return checked


def summary_chapters(src):
    """The markdown files SUMMARY.md lists, relative to src."""
    chapters = []
    for _, link in markdown_links(os.path.join(src, "SUMMARY.md")):
        path, _ = split_link(link)
        if path and not has_scheme(path):
            chapters.append(os.path.normpath(path))
    return chapters


def main():
    with open(os.path.join(ROOT, "book.toml"), "rb") as f:
        config = tomllib.load(f)
    src = os.path.join(ROOT, config.get("book", {}).get("src", "src"))
    book = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, config.get("build", {}).get("build-dir", "book"))
    if not os.path.isfile(os.path.join(book, "index.html")):
        print(f"{book}: no built book there (run mdbook build first)", file=sys.stderr)
        return 2

    broken = []
    seen = set()

    def report(who, link, reason):
        if (who, link, reason) not in seen:
            seen.add((who, link, reason))
            broken.append(f"{who}: {link} ({reason})")

    chapters = summary_chapters(src)
    sources = {html_of(c): rel(os.path.join(src, c)) for c in chapters}
    if chapters:
        # mdbook copies the first chapter to the book's index.html as well.
        sources.setdefault("index.html", rel(os.path.join(src, chapters[0])))
    listed = set(chapters) | {"SUMMARY.md"}
    pages = []
    for dirpath, _, files in os.walk(src):
        for name in sorted(files):
            if name.endswith(".md"):
                md = os.path.relpath(os.path.join(dirpath, name), src)
                pages.append(md)
                if md not in listed:
                    report(rel(os.path.join(src, md)), md, "not listed in docs/SUMMARY.md, so not in the book")

    in_html, with_anchor = check_book(book, src, sources, report)
    in_md = sum(check_markdown(os.path.join(src, md), src, book, True, report) for md in sorted(pages))
    in_readme = sum(check_markdown(os.path.join(ROOT, md), src, book, False, report) for md in EXTRA_MARKDOWN)

    for line in broken:
        print(line)
    if broken:
        print(f"{len(broken)} broken link(s)")
        return 1
    print(f"links fine: {in_html} in the built book ({with_anchor} with an anchor), "
          f"{in_md} from its markdown into the repository, {in_readme} in {', '.join(EXTRA_MARKDOWN)}; "
          f"{len(pages)} pages, all in SUMMARY.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
