from semgest.retrieval.task import format_answer, parse_answer, prompt_prefix


def test_round_trip(catalog):
    text = "I am asking you, not anyone else, about a big thing."
    words = text.split()
    placed = [(3, "point_at_you"), (9, "big")]
    answer = format_answer(words, placed, catalog)
    assert "you, (00 POINT AT YOU) not" in answer
    parsed = parse_answer(answer, text, catalog)
    assert [(p.word_index, p.gesture_id) for p in parsed.placements] == placed
    assert (parsed.tags, parsed.exact, parsed.invalid, parsed.repairs) == (2, 2, 0, 0)


def test_parse_repairs_labels_ids_and_text(catalog):
    text = "We count one by one and then stop."
    answer = "We count (99 COUNT ONE) one by one and (02 WRONG) then stop (77 NOPE)."
    parsed = parse_answer(answer, text, catalog)
    assert [(p.word_index, p.gesture_id) for p in parsed.placements] == [(1, "count_one"),
                                                                        (5, "small")]
    assert parsed.invalid == 1 and parsed.exact == 0
    assert parsed.repairs >= 3  # a label without its id, an id with a wrong label, "stop"


def test_parse_maps_dropped_words_to_the_original(catalog):
    text = "This is a really big problem."
    parsed = parse_answer("This is a big (01 BIG) problem.", text, catalog)
    assert [(p.word_index, p.word) for p in parsed.placements] == [(4, "big")]
    assert parsed.repairs == 1


def test_prefix_lists_every_gesture(catalog):
    prefix = prompt_prefix(catalog, shots=[("Hi you.", "Hi you. (00 POINT AT YOU)")])
    assert all(f"{e.code} {e.label}" in prefix for e in catalog.entries)
    assert prefix.endswith("<|im_start|>user\n")
