"""MkDocs hook: show the Sphinx roles of the docstrings (:func:`x`, :class:`x`, ...) as code.

The docstrings are numpydoc with Sphinx cross-reference roles; mkdocstrings renders the
target as code and leaves the role name in front of it. This drops the role name.
"""

import re

_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|data|mod|obj|exc):(?=<code>)")


def on_page_content(html: str, **kwargs: object) -> str:
    return _ROLE.sub("", html)
