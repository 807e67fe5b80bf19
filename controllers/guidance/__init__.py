"""Outer-loop guidance laws; each turns (state, wind, path) into a bank reference."""

from controllers.guidance.base import Guidance, GuidanceInput, GuidanceOutput

__all__ = ["Guidance", "GuidanceInput", "GuidanceOutput"]
