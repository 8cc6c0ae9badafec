"""python -m harness.fmus.arm_tables: rewrite the built-in arms' tables from the installed example-robot-data."""

from . import write

if __name__ == "__main__":
    for written in write():
        print(written)
