"""Private helpers the scene kinds share (as scikit-image's ``_shared``).

``numerics`` robust statistics and fits, ``plot`` the figure back end,
``camera`` the synthetic camera the kinds' renderers draw with,
``scenefolder`` writing a synthetic scene folder.
"""
