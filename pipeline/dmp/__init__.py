"""Dynamic movement primitives (thesis ch. 4.2, eqs. 4.1-4.10) and coupled leg oscillators (ch. 7.2.3, eq. 7.1).

- :mod:`.canonical`: discrete (eq. 4.3) and rhythmic (eq. 4.4) canonical systems.
- :mod:`.transformation`: transformation system (eq. 4.1), :class:`DiscreteDMP` (eq. 4.2), :class:`RhythmicDMP`
  (eqs. 4.4, 4.5); exact-exponential fixed-step integration, online parameter changes, batch rollout.
- :mod:`.fit`: target forcing term (eq. 4.6), batch LWR (eqs. 4.7-4.9), RLS with forgetting (eq. 4.10).
- :mod:`.oscillators`: :class:`PhaseOscillators`, two legs coupled as in eq. 7.1 with phase resetting.
"""
from pipeline.dmp.canonical import DiscreteCanonical, RhythmicCanonical
from pipeline.dmp.fit import derivatives, f_target, lwr_batch, lwr_rls
from pipeline.dmp.oscillators import PhaseOscillators
from pipeline.dmp.transformation import DiscreteDMP, RhythmicDMP, transition

__all__ = ["DiscreteCanonical", "RhythmicCanonical", "DiscreteDMP", "RhythmicDMP", "PhaseOscillators",
           "derivatives", "f_target", "lwr_batch", "lwr_rls", "transition"]
