"""Composed networks: embedder, extractor and the embed-attack-extract pipeline."""
from lit_meshwm.models.embedder import MeshEmbedder
from lit_meshwm.models.extractor import MeshExtractor
from lit_meshwm.models.features import FeatureModule
from lit_meshwm.models.watermarker import Watermarker

__all__ = ["FeatureModule", "MeshEmbedder", "MeshExtractor", "Watermarker"]
