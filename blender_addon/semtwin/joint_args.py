"""Joint values as people type them: "stage.x=12.5,stage.tilt=10" (mm and degrees)."""


def parse_joint_assignments(text):
    """{name: value} from a comma-separated list of name=value; ValueError says which part is wrong."""
    values = {}
    if text is None or not text.strip():
        return values
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        name, sep, number = part.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"joint assignment {part!r} is not of the form name=value (e.g. stage.x=12.5)")
        try:
            value = float(number)
        except ValueError:
            raise ValueError(f"joint assignment {part!r}: {number.strip()!r} is not a number") from None
        if name in values:
            raise ValueError(f"joint {name!r} is given twice")
        values[name] = value
    return values
