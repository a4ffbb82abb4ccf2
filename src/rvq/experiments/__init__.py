"""The paper's experiments, one module each, each configured by one frozen dataclass."""
