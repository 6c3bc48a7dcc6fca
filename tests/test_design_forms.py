"""The dispatch table of the criteria's design forms (asymdesign.design.forms)."""

from __future__ import annotations

import pytest

from asymdesign.criteria import METHODS
from asymdesign.design import forms
from asymdesign.design.forms import BEST_DESIGN_CRITERION, DESIGN_FORMS, design_form, design_method
from asymdesign.errors import ModelError


def test_every_criterion_has_its_design_forms():
    for m in METHODS:
        form = design_form(m)
        assert form.name == m and form is DESIGN_FORMS[m]
        assert form.nlp_levels and form.nlp_levels[0] == "a"


def test_best_means_the_damping_weighted_criterion():
    assert design_method("best") == BEST_DESIGN_CRITERION == "damping_weighted"
    with pytest.raises(ValueError, match="choose one of shapiro, damping_weighted, best"):
        design_method("nope")
    with pytest.raises(ValueError, match="unknown method 'best'"):
        design_method("best", best=False)


def test_a_criterion_without_design_form_is_a_model_error(monkeypatch):
    monkeypatch.setattr(forms, "METHODS", (*METHODS, "toy"))
    with pytest.raises(ModelError, match="'toy' has no design form"):
        design_form("toy")
    with pytest.raises(ModelError, match="no design form"):
        design_method("toy")
    with pytest.raises(ValueError, match="unknown method"):
        design_form("nope")
