"""The exceptions of the export: a scene that cannot be rendered, a render stopped while reading."""


class SyncError(Exception):
    """The scene cannot be rendered as it is (no camera, ...); the message is for the user."""


class SyncCancelled(Exception):
    """The user stopped the render (Esc) while the scene was being read."""
