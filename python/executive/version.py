"""The version of oos, as recordings and logs report it."""

VERSION = "0.1.0"
