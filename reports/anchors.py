"""Stable HTML anchors of claims: ``claim_anchor("T3.1/ex1/proposed/ref/ISE")`` ->
``"claim-t3.1-ex1-proposed-ref-ise"``.

The ledger page gives each claim's row this id and the chapter pages link to
``ledger.html#<anchor>``; both call :func:`claim_anchor`, so the two always agree.  An anchor
depends only on the claim id (not on its position, on the chapters built or on other claims of
the build), so a link stays valid from one report to the next.

Rule: the id lowercased, every character outside ``[a-z0-9._-]`` replaced by ``-``, prefixed
``claim-``.  That mapping loses case and the replaced characters, so two ids can map to the same
text (the project's ``T5.5/M/nominal`` and ``T5.5/m/nominal``); every id of the project's claims
files (:data:`reports.claims.CLAIMS_DIR`) whose text is shared by another one gets ``-`` and the
first 8 hex digits of the SHA-256 of the id appended (``claim-t5.5-m-nominal-1a2b3c4d``), all
of them, so that no anchor depends on which of the ids came first.  The ledger page checks that
the anchors of the claims it shows are distinct (:func:`check_unique`), which can only fail for
claims files outside the project (a test's) holding ids that differ only in case or punctuation.

Glossary entries (the definitions on the index page, linked from every status badge and basis
word of the chapter pages, the errata page and the ledger) have the ids of
:func:`glossary_anchor` (``status-reproduced``, ``basis-computed``); the templates (a Jinja
global, :func:`reports.render.environment`) and the ledger's data both take them from here.
"""

from __future__ import annotations

import hashlib
import re
from collections import Counter
from collections.abc import Iterable
from functools import lru_cache

from reports.claims import ClaimsError, claim_files, load_file

PREFIX = "claim-"
#: The page that holds the glossary, and the kinds of its entries (the id prefix of each).
GLOSSARY_PAGE = "index.html"
GLOSSARY_KINDS = ("status", "basis", "artifact", "band")
HASH_DIGITS = 8
_OUTSIDE = re.compile(r"[^a-z0-9._-]")


def plain_anchor(claim_id: str) -> str:
    """The anchor text before disambiguation: ``claim-`` + the id lowercased, characters outside
    ``[a-z0-9._-]`` replaced by ``-``."""
    return PREFIX + _OUTSIDE.sub("-", claim_id.lower())


def id_hash(claim_id: str) -> str:
    """The first :data:`HASH_DIGITS` hex digits of the SHA-256 of the id (UTF-8)."""
    return hashlib.sha256(claim_id.encode("utf-8")).hexdigest()[:HASH_DIGITS]


@lru_cache(maxsize=1)
def _ambiguous() -> frozenset[str]:
    """The ids of the project's claims files whose plain anchor is shared by another id."""
    ids = [c.id for path in claim_files().values() for c in load_file(path)]
    counts = Counter(plain_anchor(i) for i in ids)
    return frozenset(i for i in ids if counts[plain_anchor(i)] > 1)


def claim_anchor(claim_id: str) -> str:
    """The HTML id of a claim's ledger row (see the module docstring for the rule)."""
    if not isinstance(claim_id, str) or not claim_id:
        raise ValueError(f"a claim id must be a non-empty string, not {claim_id!r}")
    anchor = plain_anchor(claim_id)
    if claim_id in _ambiguous():
        anchor += "-" + id_hash(claim_id)
    return anchor


def check_unique(claim_ids: Iterable[str]) -> dict[str, str]:
    """``{claim id: anchor}`` of distinct ids; :class:`~reports.claims.ClaimsError` naming two ids
    that share an anchor (ids outside the project's claims files that differ only in case or in
    characters outside ``[a-z0-9._-]``)."""
    out: dict[str, str] = {}
    owner: dict[str, str] = {}
    for cid in claim_ids:
        a = claim_anchor(cid)
        if a in owner and owner[a] != cid:
            raise ClaimsError(f"claims {owner[a]!r} and {cid!r} have the same ledger anchor "
                              f"{a!r}: ids must differ in more than case and punctuation")
        owner[a] = cid
        out[cid] = a
    return out


def glossary_anchor(kind: str, name: str) -> str:
    """The HTML id of a glossary entry on the index: ``glossary_anchor("status", "reproduced")``
    -> ``"status-reproduced"`` (``kind`` one of :data:`GLOSSARY_KINDS`; the name lowercased,
    characters outside ``[a-z0-9._-]`` as ``-``: the project's names are ``[a-z-]`` words)."""
    if kind not in GLOSSARY_KINDS:
        raise ValueError(f"unknown glossary kind {kind!r}: one of {', '.join(GLOSSARY_KINDS)}")
    if not isinstance(name, str) or not name:
        raise ValueError(f"a glossary name must be a non-empty string, not {name!r}")
    return f"{kind}-{_OUTSIDE.sub('-', name.lower())}"


def glossary_href(kind: str, name: str) -> str:
    """The link to a glossary entry from any page of the report: ``index.html#status-...``."""
    return f"{GLOSSARY_PAGE}#{glossary_anchor(kind, name)}"
