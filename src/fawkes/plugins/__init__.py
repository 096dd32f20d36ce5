"""Bundled plugins: each subpackage ``fawkes.plugins.<name>`` is loadable by its name.

A bundled plugin is an ordinary plugin (a :class:`fawkes.plugin.Plugin` subclass in the
subpackage's ``__init__``, or named by ``PLUGIN``) that uses only the public API.
"""
