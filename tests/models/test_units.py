import math

import pytest

from models.errors import InputError
from models.units import INCH_M, parse_length


@pytest.mark.parametrize(
    ("text", "expected_m"),
    [("0.25in", 0.25 * INCH_M), ("6.35mm", 6.35e-3), ("0.00635m", 0.00635), (" 1 cm ", 0.01)],
)
def test_parse_length(text: str, expected_m: float) -> None:
    assert math.isclose(parse_length(text, "thickness"), expected_m, rel_tol=1e-12)


@pytest.mark.parametrize("bad", ["0.25", "0.25ft", "abc", "", "nanin", 0.25])
def test_parse_length_rejects(bad: object) -> None:
    with pytest.raises(InputError) as err:
        parse_length(bad, "thickness")  # type: ignore[arg-type]
    message = str(err.value)
    assert message.startswith("thickness: got ")
    assert "accepted" in message
