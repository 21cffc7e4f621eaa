"""The algorithms' names: one list, from which the command line, the comparison and the
records take theirs."""

import pytest

from pipeline.chain.algorithms import ALGORITHMS, LABELS, MPC, label, parse_label
from pipeline.cueing.washouts.registry import REGISTRY


def test_every_washout_and_the_mpc_is_offered_and_each_label_reads_back():
    assert ALGORITHMS == (*REGISTRY, MPC)
    assert set(LABELS) == {*ALGORITHMS, "mpc+future"}
    for algo in ALGORITHMS:
        assert parse_label(label(algo)) == (algo, False)
    assert parse_label(label(MPC, known_future=True)) == (MPC, True)


@pytest.mark.parametrize("text", ["optimal+future", "lqr", "", "mpc+future+future"])
def test_a_label_of_no_algorithm_is_refused_naming_the_choices(text):
    with pytest.raises(ValueError, match="choose from classical, optimal, ga, mpc, mpc"):
        parse_label(text)
