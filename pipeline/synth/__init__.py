"""The synthetic Vicon lab: physically consistent recordings of a subject walking normally and robot-like.

The thesis' own captures are not public, so the embedded default data in ``raw/`` are made here
(:func:`pipeline.synth.lab.build_raw`). The generator is also the ground truth every later stage is tested
against: each pass comes with a JSON of its true events, per-stride parameters and CoP region times.

Modules: :mod:`.anthropometry` (segment lengths and masses), :mod:`.conditions` (Table 5-3/5-4 targets),
:mod:`.schedule` (footholds and event times), :mod:`.feet` (rigid hindfoot kinematics), :mod:`.body`
(pelvis, legs, trunk, markers), :mod:`.kinetics` (CoM, ground reactions, CoP, plates), :mod:`.lab` (passes,
lab frame, noise and gaps, files).
"""
