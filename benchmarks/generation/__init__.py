"""The generation-quality benchmark (benchmarks/generation_quality.py): COSMO against its rivals.

budget       how much a run trains and samples (FULL, QUICK)
cache        the trained-model cache, keyed by the resolved training config
rivals       what the rivals train on and with (Baseline1-3 with the shipped COSMO's settings, VAE, GAN)
sequences    the s_0, s_L pair every study generates between
diversity    1. diversity against the fraction of training data
transitions  2. transition error on held-out gaps
nonlinearity 3. a transition with the second clip rotated
style_space  4. t-SNE of the style features
kinematics   5. kinematic plausibility of whole generated sequences
report       the markdown
run          every study in one run: the results record and the plots
"""
