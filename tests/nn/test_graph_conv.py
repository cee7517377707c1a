import torch
from helpers import assert_close
from torch_geometric.nn import GraphConv as PyGGraphConv

from lit_meshwm.geometry import edges_from_faces, mean_adjacency
from lit_meshwm.nn import GraphConv, GraphResBlock


def test_graph_conv_repr_and_shape(icosphere):
    conv = GraphConv(3, 8)
    assert str(conv) == "GraphConv(3, 8, degree_norm=True)"
    assert conv(icosphere.pos, icosphere.edge_index).shape == (162, 8)


def test_graph_conv_hand_computed_three_vertex_path():
    # path 0 - 1 - 2; W0 = I, W1 = 2 I, bias 0: f'_i = f_i + 2 mean_{j in N(i)} f_j
    edge_index = torch.tensor([[0, 1, 1, 2], [1, 0, 2, 1]])
    x = torch.tensor([[1.0], [2.0], [4.0]])
    conv = GraphConv(1, 1)
    with torch.no_grad():
        conv.lin_root.weight.fill_(1.0)
        conv.lin_rel.weight.fill_(2.0)
        conv.lin_rel.bias.zero_()
    expected = torch.tensor([[1 + 2 * 2.0], [2 + 2 * 2.5], [4 + 2 * 2.0]])
    assert_close(conv(x, edge_index), expected)
    adj = mean_adjacency(edge_index, 3)
    assert_close(conv(x, adj), expected)
    conv_sum = GraphConv(1, 1, degree_norm=False)
    conv_sum.load_state_dict(conv.state_dict())
    assert_close(conv_sum(x, edge_index), torch.tensor([[1 + 4.0], [2 + 10.0], [4 + 4.0]]))
    assert_close(conv_sum(x, mean_adjacency(edge_index, 3, normalize=False)), torch.tensor([[5.0], [12.0], [8.0]]))


def test_graph_conv_matches_pyg_graph_conv_mean(icosphere):
    torch.manual_seed(0)
    ours, ref = GraphConv(3, 16), PyGGraphConv(3, 16, aggr="mean")
    ours.load_state_dict(ref.state_dict())
    assert_close(ours(icosphere.pos, icosphere.edge_index), ref(icosphere.pos, icosphere.edge_index), atol=1e-5)


def test_sparse_and_gather_scatter_paths_agree_with_gradients(two_mesh_batch):
    torch.manual_seed(0)
    b = two_mesh_batch
    for degree_norm in (True, False):
        conv = GraphConv(3, 8, degree_norm=degree_norm)
        x1 = b.pos.clone().requires_grad_()
        x2 = b.pos.clone().requires_grad_()
        out1 = conv(x1, b.edge_index)
        out2 = conv(x2, mean_adjacency(b.edge_index, b.num_nodes, normalize=degree_norm))
        assert_close(out2, out1, rtol=1e-5, atol=1e-5)
        out1.square().sum().backward()
        out2.square().sum().backward()
        assert_close(x2.grad, x1.grad, rtol=1e-4, atol=1e-5)


def test_graph_conv_isolated_vertex_gets_only_root_term():
    conv = GraphConv(2, 3)
    x = torch.randn(2, 2)
    edge_index = torch.empty(2, 0, dtype=torch.long)
    expected = conv.lin_rel.bias + conv.lin_root(x)
    assert_close(conv(x, edge_index), expected)
    assert_close(conv(x, mean_adjacency(edge_index, 2)), expected)


def test_res_block_shapes_and_switches(icosphere):
    block = GraphResBlock(3, 8)
    assert str(block) == "GraphResBlock(3, 8)"
    assert block(icosphere.pos, icosphere.edge_index).shape == (162, 8)
    no_bn = GraphResBlock(8, 8, batch_norm=False)
    assert isinstance(no_bn.norm1, torch.nn.Identity) and isinstance(no_bn.shortcut, torch.nn.Identity)


def test_edges_from_faces_are_undirected_unique_sorted(tetrahedron):
    ei = tetrahedron.edge_index
    assert ei.shape == (2, 12)  # 6 edges, both directions
    assert (ei[0] != ei[1]).all()
    pairs = set(map(tuple, ei.t().tolist()))
    assert len(pairs) == 12 and all((j, i) in pairs for i, j in pairs)
    key = ei[0] * 4 + ei[1]
    assert (key[1:] > key[:-1]).all()
    dup = torch.cat([tetrahedron.face, tetrahedron.face.flip(0)], 1)
    assert torch.equal(edges_from_faces(dup), ei)


def test_symmetric_transpose_and_sort_free_backward_match_dense(two_mesh_batch):
    from lit_meshwm.geometry import spmm, transpose_symmetric

    b = two_mesh_batch
    for normalize in (True, False):
        adj = mean_adjacency(b.edge_index, b.num_nodes, normalize=normalize, dtype=torch.float64)
        assert_close(transpose_symmetric(adj).to_dense(), adj.to_dense().t())
        x = torch.randn(b.num_nodes, 4, dtype=torch.float64, requires_grad=True)
        g = torch.randn(b.num_nodes, 4, dtype=torch.float64)
        (spmm(adj, x) * g).sum().backward()
        assert_close(x.grad, adj.to_dense().t() @ g)
