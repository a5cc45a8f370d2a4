"""neuro: CTRNN controllers with ABCD Hebbian learning, NEAT and ES strategies (numpy + numba only).

The controller side (see docs/neuro.md):

* :class:`neuro.topology.Topology` and :func:`neuro.topology.init_params`: the thesis ``topology`` config;
* :class:`neuro.network.NetworkParams`: the compiled network every genome becomes;
* :class:`neuro.controller.CTRNNController`: many robots' networks stepped in one call;
* :class:`neuro.query.ParamSpace`: thesis Table 3.1 queries, flat [0, 1] genomes <-> networks.
"""

from neuro.controller import CTRNNController
from neuro.network import NetworkParams
from neuro.query import ParamSpace
from neuro.topology import Topology, TopologyError, init_params

__all__ = ["CTRNNController", "NetworkParams", "ParamSpace", "Topology", "TopologyError", "init_params"]
