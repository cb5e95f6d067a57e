"""The modules' hardware, perfect or imperfect: lost messages, faulty sensors and motors,
slow clocks and failing modules, between a substrate and its controller's rule."""
