"""The model card's campaign log: one Markdown table row per campaign, appended under
CAMPAIGN_HEADING of models/weights/README.md (the heading and table header are written
the first time)."""

from __future__ import annotations

from pathlib import Path

CAMPAIGN_HEADING = "## Campaign log"
COLUMNS = ("date", "trained", "selection (distilled val; detector: + val backgrounds): before -> after", "shipped",
           "real_val (12): found / pipeline PCK@0.2 box / det AP", "test: det AP / landmark PCK / found",
           "synthetic: crops PCK / frames AP", "held-out backgrounds with a false hand: pipeline / detector alone",
           "held-out video frames with a hand: FastHand / MediaPipe")
INTRO = ("`python -m training.campaign` (`make campaign`) appends a row per campaign. Selection "
         "chose the snapshots, the ship decision and the thresholds; every other column chose "
         "nothing. Pipeline figures are at the calibrated threshold, misses counted as wrong.")


def _num(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def recipe_text(recipe: dict) -> str:
    """A campaign's mix settings (its campaign.json "recipe", CampaignConfig.recipe) as text:
    "recipe: detector synthetic share 0, lr x0.1; sources by size ** 0.5"."""
    parts = [f"{kind} synthetic share {settings['synthetic_share']:g}, lr x{settings['lr_scale']:g}"
             for kind, settings in recipe["networks"].items()]
    power = recipe["source_power"]
    sources = "sources by size" if power is None else f"sources by size ** {power:g}"
    views = ", backs of hands as often as palms" if recipe.get("balance_views") else ""
    turned = recipe.get("rotations")
    turns = f", inputs and pasted hands turned with probability {turned:g}" if turned else ""
    return "recipe: " + ", ".join(parts) + f"; {sources}{views}{turns}"


def row_cells(summary: dict) -> list[str]:
    """The cells of one campaign's row from its campaign.json summary."""
    trained = "; ".join(f"{kind} {t['steps']} steps, {_num(t['minutes'], 0)} min, {_num(t['images_per_s'], 1)} img/s"
                        for kind, t in summary["training"].items())
    if "recipe" in summary:
        trained += f" ({recipe_text(summary['recipe'])})"
    selection = "; ".join(f"{kind} {_num(s['shipped_score'])} -> {_num(s['candidate_score'])}"
                          for kind, s in summary["selection"].items())
    gate = summary.get("pipeline_gate")
    if gate:
        selection += f"; calibrated pipeline F1 {_num(gate['replaced_f1'], 4)} -> {_num(gate['new_f1'], 4)}"
    shipped = ", ".join(Path(p).name for p in summary["shipped"]) or "nothing (no gain)"
    if summary.get("not_kept"):
        shipped = (f"nothing: {', '.join(Path(p).name for p in summary['not_kept'])} not kept (the calibrated "
                   "pipeline was not better; the replaced files were put back)")
    figures = summary.get("report", {})

    def pipeline(name: str) -> tuple[str, str]:
        p = figures.get(name, {}).get("pipeline")
        return ("-", "-") if not p else (f"{p['hands_found']} of {p['hands']}", _num(p["pck@0.2_box"]))

    real_found, real_pck = pipeline("real_val")
    test_found, _ = pipeline("test")
    real, test, videos = figures.get("real_val", {}), figures.get("test", {}), figures.get("held_out_videos", {})
    backgrounds = figures.get("backgrounds_test", {})
    return [summary["date"], trained, selection, shipped,
            f"{real_found} / {real_pck} / {_num(real.get('detector_ap@0.5'))}",
            f"{_num(test.get('detector_ap@0.5'))} / {_num(test.get('landmark_pck@0.2_box'))} / {test_found}",
            f"{_num(figures.get('synthetic_crops', {}).get('landmark_pck@0.2_box'))} / "
            f"{_num(figures.get('synthetic_frames', {}).get('detector_ap@0.5'))}",
            f"{_num(backgrounds.get('pipeline_frames_with_false_hand'))} / "
            f"{_num(backgrounds.get('frames_with_false_positive'))}",
            f"{_num(videos.get('fasthand_share_with_hand'))} / {_num(videos.get('mediapipe_share_with_hand'))}"]


def append_row(card: Path, summary: dict) -> None:
    """Append the campaign's row to the card's campaign log (creating the section at the end)."""
    text = card.read_text() if card.is_file() else ""
    line = "| " + " | ".join(cell.replace("|", "/") for cell in row_cells(summary)) + " |\n"
    if CAMPAIGN_HEADING not in text:
        header = "| " + " | ".join(COLUMNS) + " |\n|" + " --- |" * len(COLUMNS) + "\n"
        text = text.rstrip("\n") + f"\n\n{CAMPAIGN_HEADING}\n\n{INTRO}\n\n{header}"
    start = text.index(CAMPAIGN_HEADING)
    following = text.find("\n## ", start + len(CAMPAIGN_HEADING))
    if following == -1:
        text = text.rstrip("\n") + "\n" + line
    else:
        text = text[:following].rstrip("\n") + "\n" + line + text[following:]
    card.write_text(text)
