"""Shared fixtures for technique tests: the built-in scene at test sizes, techniques by name."""

import numpy as np
import pytest

from retrogpu.analysis import registry
from retrogpu.analysis.scene import load_scene, scene_at


@pytest.fixture(scope="session")
def studio():
    """The built-in CC0 scene (retrogpu/data/hdri/studio.exr), float32 1024×512×3."""
    return load_scene()


@pytest.fixture(scope="session")
def studio_64x32(studio):
    """The built-in scene resampled to 64×32 (what the techniques draw at size (64, 32))."""
    return scene_at(studio, (64, 32))


@pytest.fixture
def technique():
    """``technique("dx9_encodings")`` → the loaded programs/<name>/technique.py module."""
    return registry.load


def _delta_texture(width, height, value=1.0, format="A32B32G32R32F"):
    """A black RGBA texture with one texel of ``value`` at (width//2, height//2)."""
    from retrogpu import Texture
    img = np.zeros((height, width, 4))
    img[height // 2, width // 2] = value
    return Texture.from_array(img, format=format)


def _constant_texture(width, height, value, format="A32B32G32R32F"):
    """A texture whose every channel of every texel is ``value``."""
    from retrogpu import Texture
    return Texture.from_array(np.full((height, width, 4), float(value)), format=format)


@pytest.fixture
def delta_texture():
    """``delta_texture(w, h, value=1.0, format=...)``: a black texture with one lit centre texel."""
    return _delta_texture


@pytest.fixture
def constant_texture():
    """``constant_texture(w, h, value, format=...)``: a constant texture."""
    return _constant_texture
