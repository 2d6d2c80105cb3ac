"""The local web app (``robopt serve``): JSON API and the CAD page; see docs/web.md."""

from .app import MAX_BODY, create_app

__all__ = ["create_app", "MAX_BODY"]
