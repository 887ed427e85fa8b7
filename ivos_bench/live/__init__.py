"""Live teaching: a camera, a segmenter and a recorder into the IVOS raw layout."""
