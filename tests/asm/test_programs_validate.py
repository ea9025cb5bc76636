"""Every listing ``retrogpu.testing.programs`` draws passes the validator, for every version and
every option (the differential executor tests rely on it: a rejected listing fails them)."""

from hypothesis import given, settings, strategies as st

import retrogpu
from retrogpu.testing import programs

VERSIONS = ("ps_1_1", "ps_1_2", "ps_1_3", "ps_1_4", "ps_2_0")
OPTIONS = st.fixed_dictionaries(dict(
    textures=st.booleans(), samplers=st.integers(0, 16), kill=st.booleans(),
    transcendentals=st.booleans(), coissue=st.booleans(), bump=st.booleans(),
    dims=st.sampled_from([("2d",), ("cube",), ("2d", "cube", "volume")]),
    # up to and beyond the ps_2_0 arithmetic slot limit (64; sincos costs 8)
    max_arith=st.none() | st.integers(-1, 96)))


@settings(max_examples=300)
@given(version=st.sampled_from(VERSIONS), options=OPTIONS, data=st.data())
def test_every_generated_listing_validates(version, options, data):
    text = data.draw(programs(version, **options), label="listing")
    parsed = retrogpu.shader(text)          # raises ShaderError if the strategy broke a rule
    assert parsed.to_text() == text


@settings(max_examples=300)
@given(data=st.data())
def test_generated_ps_1_4_listings_validate(data):
    # the differential tests' own options: kill on, 4 samplers
    text = data.draw(programs("ps_1_4", kill=True, samplers=4), label="listing")
    retrogpu.shader(text)
