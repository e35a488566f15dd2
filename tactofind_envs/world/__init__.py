"""The World: model, data, hand, controllers and sensing behind one small interface."""
