"""The compiled core ``dial_core``, imported when a render needs it."""


class CoreMissingError(RuntimeError):
    """dial_core cannot be imported."""


def import_core():
    try:
        import dial_core
    except ImportError as error:
        raise CoreMissingError(
            "Dial's core module dial_core is not installed (the add-on ships it as a wheel): " + str(error)
        ) from error
    return dial_core
