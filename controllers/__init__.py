"""Control laws of Ye et al. (2004), one module per law; pure numpy."""
