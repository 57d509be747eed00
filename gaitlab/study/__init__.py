"""Stage 8, the study: discrimination of normal, loaded and limping walks, end to end.

* :mod:`~gaitlab.study.settings`: what is compared and how (signals, distances, ARMA order,
  DTW band).
* :mod:`~gaitlab.study.scores`: nearest-neighbour accuracies and separation of a distance matrix.
* :mod:`~gaitlab.study.run`: :func:`run_study` (``gaitlab reproduce``): references, cohort,
  similarity matrices, figures.
* :mod:`~gaitlab.study.report`: the report as Markdown.
"""
