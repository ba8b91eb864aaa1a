"""Final renders: sync the depsgraph, run a dial_core session, fill Blender's render result.

One job per module, as Cycles splits its session from its output driver:

    settings.py   RenderSettings (scene.dial as the session's arguments), RenderFrame (the
                  pixels a render covers), render_views, the memory check before allocating
    core.py       importing dial_core (CoreMissingError when the wheel is missing)
    session.py    prepare_scene (sync, build the core scene, stoppable), run_session (the pass
                  loop), render_view, render_scene (pixels without a RenderEngine)
    outcome.py    RenderOutcome (what one view's render produced), RenderOutcomes (keyed by
                  view layer and view), record_outcomes (collects what bpy.ops.render.render made)
    stats.py      the stats line, the console progress line, technique shares, noise
    result.py     writing pixels and technique passes into Blender's render result,
                  register_render_passes
    final.py      render_final: the RenderEngine's render(), composing the above per view

The same path serves F12, ``bpy.ops.render.render()`` in background mode (the CLI) and code
that wants pixels without a RenderEngine (``session.render_scene``).
"""
