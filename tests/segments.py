"""Running a scripted demonstrator for some of its segments in a live env (test helper)."""


def run_segments(env, pol, obs, segments: int):
    """Step ``pol`` until it has finished ``segments`` segments (or all); returns (obs, last info)."""
    info = {}
    while not pol.done:
        a = pol.act(obs)
        if pol.done or pol.segment >= segments:
            break
        obs, _, _, trunc, info = env.step(a)
        assert not trunc, info.get("physics_error")
    return obs, info
