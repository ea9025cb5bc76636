"""Direct3D 7 fixed-function texture stages lowered to the IR (placeholder; filled in below)."""


def lower_stages(stages):
    raise NotImplementedError
