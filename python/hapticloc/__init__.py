"""hapticloc from Python: corpora, the simulator, haptic maps, measurement models, the particle filter and
the evaluation of Platt, Permenter and Pfeiffer's haptic localizer, over numpy arrays (docs/python.md)."""
from ._hapticloc import (  # noqa: F401  (the public API)
    Corpus,
    Estimate,
    InputError,
    Map,
    Model,
    ParticleFilter,
    Simulation,
    __version__,
    evaluate,
    load_map,
    localize,
    make_model,
    model_names,
    read_corpus,
    simulate,
    simulator_config,
    swipe_seed,
    tactile_svd,
    train,
)

PAPER_MODELS = ["proprio", "proprio+tactile", "proprio+tactile-gmm", "proprio+tactile-gmm-onoff"]
