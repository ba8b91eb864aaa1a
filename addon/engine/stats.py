"""The session's stats (``dial_core.Session.stats()``) as text and progress: the stats line
Blender shows, the console line of background renders, technique shares and noise."""

# The dial integrator's techniques in stats()["techniques"]: (key of its seconds, key of its
# "ran" flag or None when it always runs, label in the stats line).
TECHNIQUE_TIMES = (
    ("eye_paths", None, "eye"),
    ("vpl", None, "VPL"),
    ("caustic", "caustics_ran", "caustic"),
    ("bias_compensation", "bias_compensation_ran", "bias comp."),
)


def stat(stats, key, default=0):
    """``stats[key]``, ``default`` when it is missing or None."""
    value = stats.get(key, default)
    return default if value is None else value


def technique_shares(stats):
    """[(label, fraction)] of the techniques that ran, largest first (the paper's Figure 11).

    The fractions are of the time all techniques took (the pass time without the film
    update), so they add up to 1. Empty for the path integrator (no techniques timed).
    """
    times = stats.get("techniques") or {}
    ran = []
    for key, flag, label in TECHNIQUE_TIMES:
        seconds = float(times.get(key) or 0.0)
        if seconds > 0.0 and (flag is None or times.get(flag)):
            ran.append((label, seconds))
    total = sum(seconds for _label, seconds in ran)
    if total <= 0.0:
        return []
    return sorted(((label, seconds / total) for label, seconds in ran), key=lambda item: -item[1])


def dial_stats_parts(stats):
    """The dial-only parts of the stats line: technique shares and VPLs kept per pass."""
    shares = technique_shares(stats)
    if not shares:
        return []
    parts = [" ".join(f"{label} {fraction:.0%}" for label, fraction in shares)]
    kept = stats.get("vpls_kept_per_pass")
    if kept is not None:
        parts.append(f"{float(kept):.0f} VPLs")
    return parts


def auto_parts(stats):
    """What the auto integrator chose for the scene and why, once it has chosen."""
    reason = stats.get("auto_reason")
    return [f"auto: {reason}"] if reason else []


def stats_line(stats, max_passes):
    passes = int(stat(stats, "passes"))
    seconds = float(stat(stats, "seconds_per_pass", 0.0))
    mrays = float(stat(stats, "rays_per_second", 0.0)) / 1e6
    of = f"/{max_passes}" if max_passes > 0 else ""
    parts = ["Dial", f"Pass {passes}{of}", f"{seconds:.2f} s/pass", f"{mrays:.1f} M rays/s"] + noise_parts(stats)
    return " | ".join(parts + auto_parts(stats) + dial_stats_parts(stats))


def console_progress_line(stats, max_passes):
    passes = int(stat(stats, "passes"))
    seconds = float(stat(stats, "seconds_per_pass", 0.0))
    mrays = float(stat(stats, "rays_per_second", 0.0)) / 1e6
    of = f"/{max_passes}" if max_passes > 0 else ""
    line = f"Dial: pass {passes}{of} {seconds:.2f} s/pass {mrays:.1f} Mrays/s"
    return " | ".join([line] + noise_parts(stats) + auto_parts(stats) + dial_stats_parts(stats))


def noise_parts(stats):
    """The film's noise estimate (squared error relative to the image's mean square), once known."""
    noise = stats.get("noise")
    return [f"noise {noise:.1e}"] if noise is not None else []


def progress_fraction(stats, settings):
    if settings.passes > 0:
        return min(stat(stats, "passes") / settings.passes, 1.0)
    if settings.time_limit > 0.0:
        return min(float(stat(stats, "elapsed", 0.0)) / settings.time_limit, 1.0)
    return 0.0
