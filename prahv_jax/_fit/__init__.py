"""Control-oriented polynomial aero models: bases, the paper's Eq. 8-9 model, least-squares fits."""
