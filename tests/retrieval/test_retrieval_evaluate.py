from semgest.retrieval.corpus import Example
from semgest.retrieval.evaluate import error_kinds, evaluate, placement_counts, set_f1
from semgest.retrieval.retriever import Retrieved
from semgest.retrieval.task import Placement


def test_placement_within_one_word_and_once_each():
    ref = [(3, "big"), (8, "no")]
    assert placement_counts([(4, "big"), (8, "no")], ref) == 2
    assert placement_counts([(5, "big")], ref) == 0  # two words off
    assert placement_counts([(3, "no")], ref) == 0  # wrong gesture
    assert placement_counts([(2, "big"), (3, "big")], ref) == 1  # one reference, one hit


def test_error_kinds_say_what_each_wrong_prediction_is():
    ref = [(3, "big"), (8, "no")]
    kinds = error_kinds([(4, "big"), (8, "yes"), (0, "no"), (5, "wave"), (2, "big")], ref)
    # (2, big) matches (3, big) first, so (4, big) repeats it; nothing matches (8, no)
    assert kinds == {"other_gesture_here": 1, "repeated": 1, "same_gesture_elsewhere": 1,
                     "other_gesture_elsewhere": 1, "in_bare_sentence": 0, "missed": 1}
    assert error_kinds([(1, "big")], [])["in_bare_sentence"] == 1


def test_set_f1():
    assert set_f1(set(), set()) == 1.0
    assert set_f1({"a", "b"}, {"a"}) == 2 / 3


class Scripted:
    def __init__(self, outputs):
        self.outputs = outputs

    def retrieve(self, text):
        placed = self.outputs[text]
        words = text.split()
        return Retrieved([Placement(i, words[i], g, g.upper()) for i, g in placed], text,
                         seconds=0.1, tags=len(placed) + 1, exact=len(placed))


def test_metrics():
    examples = [Example("1", "test", "a b c d e f g h i j", [(2, "big"), (7, "no")]),
                Example("2", "test", "k l m n o p q r s t", [])]
    scripted = Scripted({examples[0].text: [(3, "big")], examples[1].text: [(1, "no")]})
    m = evaluate(scripted, examples)
    assert m["placement_precision"] == 0.5 and m["placement_recall"] == 0.5
    assert m["gestures_per_100_words"] == 10.0 == m["reference_gestures_per_100_words"]
    assert m["valid_identifier_rate"] == 0.5  # 2 exact of 4 tags
    assert abs(m["sentence_label_f1"] - (2 / 3 + 0) / 2) < 1e-9
    assert abs(m["latency_s_per_100_words"] - 1.0) < 1e-9
    assert m["errors"] == {"other_gesture_here": 0, "repeated": 0, "same_gesture_elsewhere": 0,
                           "other_gesture_elsewhere": 0, "in_bare_sentence": 1, "missed": 1}


def test_default_mode_is_the_best_that_fits(tmp_path):
    from semgest.retrieval.retriever import default_adapter_dir, default_mode, resolve_library

    assert default_mode("local", None, tmp_path) == "finetuned"  # an adapter is given
    assert default_mode("local", tmp_path / "other_library") == "few"  # no adapter fits it
    assert default_mode("openai") == "zero"
    shipped = "finetuned" if default_adapter_dir() is not None else "few"
    assert default_mode("local") == shipped
    assert default_mode("local", resolve_library(None)) == shipped  # the same, loaded
