"""The compiled cycle's state arrays (runtime/rt_core.py's ``rt_block``): the index of
each entry of ``ist`` (int64) and ``fst`` (float64), shared by the compiled code and the
loop in Python."""

__all__ = ["RT_K", "RT_STOP", "RT_B", "RT_NSTEPS", "RT_MISSES", "RT_CONSECUTIVE",
           "RT_MISSED", "RT_WAITED", "RT_REALTIME", "RT_CODE", "RT_MISS_FAULT", "RT_T0",
           "RT_T", "RT_SPIN", "RT_THW", "RT_PERIOD", "RT_DT", "RT_TEV", "RT_WAKE", "NI", "NF"]

RT_K, RT_STOP, RT_B, RT_NSTEPS, RT_MISSES, RT_CONSECUTIVE, RT_MISSED, RT_WAITED, RT_REALTIME, \
    RT_CODE, RT_MISS_FAULT = range(11)
RT_T0, RT_T, RT_SPIN, RT_THW, RT_PERIOD, RT_DT, RT_TEV, RT_WAKE = range(8)
NI, NF = 11, 8          #: lengths of ist and fst
