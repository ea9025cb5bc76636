"""A small tokenizer shared by the ``!!RC1.0`` and ``!!TS1.0`` front ends (nvparse's flex rules).

Comments are ``/* */``, ``//`` and ``#`` (to end of line), as in nvparse ``rc1.0_tokens.l``.
Every token carries its 1-based line and column so that errors point at the text.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ShaderSyntaxError

PUNCT = "{}();,.*-+="


@dataclass(frozen=True)
class Token:
    kind: str        # "name" | "num" | "punct" | "eof"
    text: str
    line: int
    col: int


def tokenize(text: str, header: str, filename: str, suffixes=(".rgb", ".a", ".b")) -> list[Token]:
    """Split ``text`` (which must start with ``header``) into tokens.

    A name directly followed by one of ``suffixes`` (no blank between, and no further name
    character) becomes one token, as nvparse's flex rules make ``spare0.rgb`` one token.
    """
    if not isinstance(text, str):
        raise ShaderSyntaxError("program text must be a str", file=filename, line=1, col=1, rule="type")
    pos, line, col = 0, 1, 1
    n = len(text)
    # the header may be preceded by blanks only
    while pos < n and text[pos] in " \t\r\n":
        if text[pos] == "\n":
            line, col = line + 1, 1
        else:
            col += 1
        pos += 1
    if not text.startswith(header, pos):
        raise ShaderSyntaxError(f"program must start with {header}", file=filename, line=line, col=col,
                                rule="header")
    pos += len(header)
    col += len(header)
    out: list[Token] = []

    def err(msg, ln, cl, rule="token"):
        raise ShaderSyntaxError(msg, file=filename, line=ln, col=cl, rule=rule)

    while pos < n:
        c = text[pos]
        if c == "\n":
            pos, line, col = pos + 1, line + 1, 1
            continue
        if c in " \t\r":
            pos, col = pos + 1, col + 1
            continue
        if text.startswith("/*", pos):
            end = text.find("*/", pos + 2)
            if end < 0:
                err("end-of-file in comment", line, col, "comment")
            chunk = text[pos:end + 2]
            nl = chunk.count("\n")
            if nl:
                line += nl
                col = len(chunk) - chunk.rfind("\n")
            else:
                col += len(chunk)
            pos = end + 2
            continue
        if text.startswith("//", pos) or c == "#":
            end = text.find("\n", pos)
            pos = n if end < 0 else end
            continue
        if c.isascii() and (c.isalpha() or c == "_"):
            start, scol = pos, col
            while pos < n and text[pos].isascii() and (text[pos].isalnum() or text[pos] == "_"):
                pos += 1
            for suf in suffixes:
                if text.startswith(suf, pos):
                    after = pos + len(suf)
                    if after >= n or not (text[after].isascii() and (text[after].isalnum() or text[after] == "_")):
                        pos = after
                        break
            word = text[start:pos]
            col += pos - start
            out.append(Token("name", word, line, scol))
            continue
        if c.isdigit() or (c == "." and pos + 1 < n and text[pos + 1].isdigit()):
            start, scol = pos, col
            while pos < n and text[pos].isdigit():
                pos += 1
            if pos < n and text[pos] == ".":
                pos += 1
                while pos < n and text[pos].isdigit():
                    pos += 1
            if pos < n and text[pos] in "eE":
                q = pos + 1
                if q < n and text[q] in "+-":
                    q += 1
                if q < n and text[q].isdigit():
                    while q < n and text[q].isdigit():
                        q += 1
                    pos = q
            if pos < n and text[pos].isascii() and (text[pos].isalpha() or text[pos] == "_"):
                err(f"malformed number {text[start:pos + 1]!r}", line, scol)
            col += pos - start
            out.append(Token("num", text[start:pos], line, scol))
            continue
        if c in PUNCT:
            out.append(Token("punct", c, line, col))
            pos, col = pos + 1, col + 1
            continue
        err(f"unrecognized character {c!r}", line, col)
    out.append(Token("eof", "", line, col))
    return out


class Cursor:
    """Recursive-descent helper over a token list."""

    def __init__(self, tokens: list[Token], filename: str):
        self.toks = tokens
        self.i = 0
        self.filename = filename

    @property
    def tok(self) -> Token:
        return self.toks[self.i]

    def peek(self, k: int = 1) -> Token:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def next(self) -> Token:
        t = self.toks[self.i]
        if t.kind != "eof":
            self.i += 1
        return t

    def is_(self, text: str, k: int = 0) -> bool:
        t = self.peek(k) if k else self.tok
        return t.kind in ("punct", "name") and t.text == text

    def error(self, msg: str, tok: Token | None = None, rule: str = "syntax"):
        t = tok or self.tok
        raise ShaderSyntaxError(msg, file=self.filename, line=t.line, col=t.col, rule=rule)

    def expect(self, text: str, what: str | None = None) -> Token:
        t = self.tok
        if t.kind in ("punct", "name") and t.text == text:
            return self.next()
        found = "end of program" if t.kind == "eof" else repr(t.text)
        self.error(f"expected {what or repr(text)}, found {found}")

    def number(self) -> float:
        sign = 1.0
        if self.is_("-") or self.is_("+"):
            sign = -1.0 if self.next().text == "-" else 1.0
        t = self.tok
        if t.kind != "num":
            found = "end of program" if t.kind == "eof" else repr(t.text)
            self.error(f"expected a number, found {found}")
        self.next()
        value = sign * float(t.text)
        if value != value or value in (float("inf"), float("-inf")):
            self.error(f"number {t.text!r} is not finite", t)
        return value
