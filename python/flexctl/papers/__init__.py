"""The paper reproductions: the plants of the papers (:mod:`flexctl.papers.plants`), the STM scanner study
(:mod:`flexctl.papers.stm`) and the demos (:mod:`flexctl.papers.demos`, ``python -m flexctl demo NAME``).

They build on the library (shaping, identification, hysteresis, simulation, the core and the references); the
library never imports them.
"""
