"""What the tests share: FMU wrappers over FMPy, a hand-stepped loop, the independent numpy models, a small campaign."""
