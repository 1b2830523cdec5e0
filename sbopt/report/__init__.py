"""The self-contained HTML report of a run folder: the installation schedule first, then per
case the recommendation and why, its figures and tables (:mod:`.html` the page and its
sections, :mod:`.figures` the plots, :mod:`.words` the words and numbers)."""
