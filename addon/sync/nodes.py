"""Reading Blender shader node graphs, shared by the material and world exports.

``find_source`` follows an input upstream to the node that produces its value, through
reroutes, muted nodes (their internal links), node groups and their Group Input nodes.
``input_value`` reads an input whose value Dial can know without evaluating nodes: its own
value (or the group node input it leads to) when nothing drives it, else the output of a
constant node (Value, RGB). Materials compile what else drives an input (``texture.py``).
"""

import warnings as _py_warnings

# Shader nodes nested deeper than this (Mix and Add Shaders, one level each) are cut off
# with a warning, by the material and the world export alike.
MAX_SHADER_DEPTH = 64
# Links followed from one input before giving up: guards against cycles through groups.
MAX_LINK_STEPS = 256

CONSTANT_NODES = ("ShaderNodeRGB", "ShaderNodeValue")
LUMA = (0.2126, 0.7152, 0.0722)


def uses_nodes(id_data):
    """Whether a material or world uses its node tree (``use_nodes`` is deprecated in Blender 5)."""
    with _py_warnings.catch_warnings():
        _py_warnings.simplefilter("ignore", DeprecationWarning)
        return bool(getattr(id_data, "use_nodes", True))


def active_output(node_tree):
    """The material (or world) output node Cycles would use, or None."""
    return node_tree.get_output_node("CYCLES")


def active_surface_socket(node_tree):
    """The Surface input of the material (or world) output Cycles would use, or None."""
    output = active_output(node_tree)
    if output is None:
        return None
    return output.inputs.get("Surface")


def output_input_is_linked(output, name):
    """Whether the output node's input ``name`` (Volume, Displacement) leads to a node."""
    socket = output.inputs.get(name) if output is not None else None
    return socket is not None and find_source(socket)[0] is not None


def input_is_linked(node, name, groups):
    socket = node.inputs.get(name)
    return socket is not None and find_source(socket, groups)[0] is not None


def _enabled_links(socket):
    return [link for link in socket.links if link.is_valid and not getattr(link, "is_muted", False)]


def _group_output_node(tree):
    outputs = [node for node in tree.nodes if node.bl_idname == "NodeGroupOutput"]
    for node in outputs:
        if getattr(node, "is_active_output", False):
            return node
    return outputs[0] if outputs else None


def _socket_by_identifier(sockets, identifier):
    for socket in sockets:
        if socket.identifier == identifier:
            return socket
    return None


def find_source(input_socket, groups=()):
    """Follow a node input upstream to the node that produces its value.

    Returns ``(node, output_socket, groups, socket_with_value)``: ``node`` is None when the
    input is effectively unlinked, and ``socket_with_value`` is then the socket whose
    ``default_value`` applies (the input itself, or a group node's input). ``groups`` is the
    stack of group nodes entered, so that Group Input nodes lead back out again.
    """
    socket = input_socket
    for _ in range(MAX_LINK_STEPS):
        links = _enabled_links(socket)
        if not links:
            return None, None, groups, socket
        link = links[0]
        node, out_socket = link.from_node, link.from_socket

        if node.bl_idname == "NodeReroute":
            socket = node.inputs[0]
            continue
        if node.mute:
            passed = [link for link in node.internal_links if link.to_socket == out_socket]
            if not passed:
                return None, None, groups, None
            socket = passed[0].from_socket
            continue
        if node.bl_idname == "ShaderNodeGroup":
            tree = node.node_tree
            group_output = _group_output_node(tree) if tree else None
            inner = _socket_by_identifier(group_output.inputs, out_socket.identifier) if group_output else None
            if inner is None:
                return None, None, groups, None
            groups = groups + (node,)
            socket = inner
            continue
        if node.bl_idname == "NodeGroupInput":
            if not groups:
                return None, None, groups, None
            group_node, groups = groups[-1], groups[:-1]
            outer = _socket_by_identifier(group_node.inputs, out_socket.identifier)
            if outer is None:
                return None, None, groups, None
            socket = outer
            continue
        return node, out_socket, groups, None
    return None, None, groups, None


def own_value(socket):
    """The socket's ``default_value``, or None for a socket without one (a shader socket)."""
    return socket.default_value if hasattr(socket, "default_value") else None


def input_value(socket, groups=(), constant_nodes=CONSTANT_NODES):
    """What gives the input ``socket`` its value: ``(value, None)`` when Dial knows the value (the
    ``default_value`` of the socket, or of the group node input it leads to, when no node drives
    it; the output of a node of a type in ``constant_nodes`` when one does), else ``(None, node)``
    with the node that drives it. ``value`` may be None for an undriven socket without a value."""
    source, out_socket, _groups, value_socket = find_source(socket, groups)
    if source is None:
        holder = value_socket if value_socket is not None and hasattr(value_socket, "default_value") else socket
        return own_value(holder), None
    if source.bl_idname in constant_nodes and hasattr(out_socket, "default_value"):
        return out_socket.default_value, None
    return None, source
