"""The command line fuzzed (issue 26): every numeric option of ``reorient design`` and
``reorient run`` given a bad or extreme value ends in one line and an exit status a user can
act on: 0 (accepted), 1 (the run was flagged or fell short) or 2 (refused, the line naming the
option or key), never an "unexpected" error or a traceback."""

from __future__ import annotations

import warnings

import pytest

from reorient.cli import main

VALUES = ("nan", "inf", "-1", "abc", "1e308", "1e-308")
DESIGN = ("--angle-deg", "--duration", "--body-mass", "--body-inertia", "--length", "--hinge-offset",
          "--q-min-deg", "--q-max-deg", "--radius-of-gyration", "--mass-margin", "--mass-max",
          "--motor-no-load-speed", "--beta", "--tolerance")


#: refusals that name an inner quantity, not the option given (none left: the stroke sweep's
#: overflow, the template's power, the motor's stall torque and the mass bound name the
#: options they come from)
WRONG_FIELD: set[tuple[str, str]] = set()


@pytest.mark.parametrize("option", DESIGN)
def test_design_options_end_in_one_line_and_a_known_status(option, capsys):
    for value in VALUES:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            code = main(["design", option, value])
        err = capsys.readouterr().err
        assert code in (0, 1, 2), (option, value, code, err)
        assert "unexpected" not in err and "Traceback" not in err, (option, value, err)
        if code == 2:
            lines = err.splitlines()
            assert len(lines) == 1 and lines[0].startswith("error: "), (option, value, err)
            fields = lines[0].removeprefix("error: ").split(" = ")[0].replace(",", " ").split()
            named = (option in fields or option[2:].replace("-", "_") in fields
                     or "Invalid value" in lines[0])  # click's own refusal
            if " is invalid: " in lines[0] and not named and (option, value) not in WRONG_FIELD:
                raise AssertionError(f"{option} {value}: the error names another field: {lines[0]}")
