"""How a schema field declares its allowed values: :func:`spec` puts a :class:`Check` (bounds, choices) in the
field's metadata, where :mod:`mimic.config.checks` reads it.

It is apart from the checks so that the schema can use it without importing the engine that walks the schema.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from omegaconf import ListConfig


@dataclass(frozen=True)
class Check:
    """Allowed values of a field: bounds (``ge``/``gt``/``le``) and/or a set of ``choices``. For a list field the
    bounds apply to every item. ``None`` always passes (whether a field may be null is its type's business)."""

    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    choices: tuple | None = None

    def problem(self, value) -> str | None:
        """Why ``value`` is not allowed, or None."""
        if value is None:
            return None
        if isinstance(value, (list, tuple, ListConfig)):
            for item in value:
                if (why := self.problem(item)) is not None:
                    return f"every item {why}"
            return None
        if self.choices is not None:
            return None if value in self.choices else f"must be one of {list(self.choices)}"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return "must be a number"
        if self.ge is not None and not value >= self.ge:
            return f"must be >= {self.ge:g}"
        if self.gt is not None and not value > self.gt:
            return f"must be > {self.gt:g}"
        if self.le is not None and not value <= self.le:
            return f"must be <= {self.le:g}"
        return None


def spec(default, *, ge=None, gt=None, le=None, choices=None):
    """A dataclass field with its default and its allowed values (checked by
    :func:`mimic.config.checks.validate_config`). A callable ``default`` is a default factory (for lists)."""
    check = Check(ge, gt, le, tuple(choices) if choices is not None else None)
    if callable(default):
        return field(default_factory=default, metadata={"check": check})
    return field(default=default, metadata={"check": check})
