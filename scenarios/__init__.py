"""The shipped scenario files, installed as package data of ``trailblaze.scenarios``."""
